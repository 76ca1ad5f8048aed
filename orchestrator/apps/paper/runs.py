"""The FE runs of the dynamic part of ``pcosim paper``: co-simulations of the shipped FE
scenario and runs of the monolithic solver, in a pool of worker processes (each function is
module-level so that it can be pickled; every worker imports the models and loads its FMUs
itself)."""
from __future__ import annotations

import multiprocessing as mp
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace

import numpy as np
from tqdm import tqdm

import catenary_model as cm
from catenary_model.fe import FEMonolithic, assemble, load_design
from pantograph_model import PantographParameters

from ...build import REPO_ROOT
from ...run import run_scenario
from ...scenario import load_scenario
from ...stats import harmonics_of_record, lowpass
from .reference import DYNAMIC, SCENARIO

__all__ = ["cosim_case", "monolithic_case", "run_cases"]

_WORKER_MODELS: dict = {}  # mesh size -> assembled FE model of the seed line, per worker process


def _worker_model(mesh: float):
    if mesh not in _WORKER_MODELS:
        _WORKER_MODELS[mesh] = assemble(load_design("seed"), mesh)
    return _WORKER_MODELS[mesh]


def cosim_case(v_kmh: float, mesh: float, build_dir, harmonics=None, span_length: float | None = None) -> dict:
    """One co-simulation of ``scenarios/fe_single.toml`` (CatenaryFE + Pantograph3Mass FMUs,
    iterative coupling) at v_kmh with F_m of Eq. 41 on the catenary and as the pantograph's
    uplift, from x = 130 m to 1820 m, evaluated over x in [455, 1625] m. With ``harmonics``
    (harmonic numbers of the span, ``span_length`` [m], default the seed line's) also the FE
    force's harmonics over the window (full rate) and its
    20 Hz low-passed record there (every ``record_decimation``-th step)."""
    t_wall = time.perf_counter()
    D = DYNAMIC
    v, Fm, dt = v_kmh / 3.6, float(cm.max_mean_contact_force(v_kmh)), D["dt_s"]
    x0, x1 = D["x_start_m"], D["x_end_m"]
    a, b = D["window_m"]
    n_steps = int(round((x1 - x0) / v / dt))
    stop = round(n_steps * dt, 9)
    sc = load_scenario(REPO_ROOT / SCENARIO)
    sc = sc.with_parameters({"catenary.speed": v, "catenary.F_mean": Fm, "pantograph.F_static": Fm,
                             "catenary.x_start": x0, "catenary.mesh_size": mesh})
    sc = sc.with_run(stop_time=stop, step=dt)
    sc = replace(sc, evaluation=replace(sc.evaluation, start=(a - x0) / v, end=(b - x0) / v,
                                        lowpass_hz=D["lowpass_hz"]))
    res = run_scenario(sc, build_dir=build_dir, progress=False, write_plots=False)
    st = res.statistics["pantograph"]
    summ = res.summary
    out = {"kind": "cosim", "v_kmh": float(v_kmh), "F_mean_N": Fm, "status": res.outcome.status,
           "message": res.outcome.message, "steps": int(res.outcome.steps),
           "simulated_s": float(res.time[-1]) if res.time.size else 0.0, "stop_time_s": stop,
           "window_s": [sc.evaluation.start, sc.evaluation.end],
           "algorithm": summ["settings"]["algorithm"], "tolerance": summ["settings"]["tolerance"],
           "iterations_per_step": summ["iterations_per_step"],
           "run_wall_s": float(res.outcome.wall_time), "setup_s": float(summ["setup_time_s"])}
    for key in ("std", "mean", "max", "min", "contact_loss_pct", "uplift_max_m", "window_check"):
        out[key] = st.get(key)
    if harmonics is not None and res.time.size > 8:
        t, x, F = res.time, res.data["catenary.x_1"], res.data["pantograph.F_contact"]
        sel = (x >= a) & (x <= b)
        span = load_design("seed").span_length if span_length is None else span_length
        Fn, F0 = harmonics_of_record(x[sel], F[sel], span, harmonics)
        dec = D["record_decimation"]
        out["harmonics"] = {"n": [int(k) for k in harmonics], "F_n": Fn, "mean_N": float(F0)}
        out["record"] = {"x": x[sel][::dec].copy(), "F_lp": lowpass(t, F, D["lowpass_hz"])[sel][::dec].copy(),
                         "decimation": dec}
        out["x_speed_check_m"] = float(np.max(np.abs(x - (x0 + v * t))))  # x_1 = x_start + v t
    out["wall_s"] = time.perf_counter() - t_wall
    return out


def monolithic_case(v_kmh: float, L: float, mesh: float) -> dict:
    """Two pantographs L apart on the FE seed line, the in-process monolithic solver
    (:class:`catenary_model.fe_monolithic.FEMonolithic`, HHT, 1 ms): the trailing one from
    x = 130 m, the leading one from 130 + L m until it reaches 1820 m; the trailing one's
    sigma of the 20 Hz low-passed force over its positions in [455, min(1625, 1820 - L)] m
    (and the leading one's over [455, 1625] m)."""
    t_wall = time.perf_counter()
    D = DYNAMIC
    v, Fm, dt = v_kmh / 3.6, float(cm.max_mean_contact_force(v_kmh)), D["dt_s"]
    x0, x1 = D["x_start_m"], D["x_end_m"]
    a, b = D["window_m"]
    model = _worker_model(mesh)
    t_model = time.perf_counter() - t_wall
    S = FEMonolithic(model, PantographParameters(F_static=Fm), h=dt, v=v, x0=x0, offsets=(L, 0.0))
    n = int(round((x1 - x0 - L) / v / dt))
    F = np.empty((n + 1, 2))
    F[0] = S.contact_forces
    t_steps = time.perf_counter()
    for i in range(1, n + 1):
        F[i] = S.step(dt)[:2]
    t_steps = time.perf_counter() - t_steps
    t = dt * np.arange(n + 1)
    x_tr = x0 + v * t
    x_le = x_tr + L
    pos = S.positions()
    hi = min(b, x1 - L)
    lp = D["lowpass_hz"]
    Ft, Fl = lowpass(t, F[:, 1], lp), lowpass(t, F[:, 0], lp)
    st, sl = (x_tr >= a) & (x_tr <= hi), (x_le >= a) & (x_le <= b)
    return {"kind": "monolithic", "v_kmh": float(v_kmh), "L_m": float(L), "F_mean_N": Fm, "status": "completed",
            "steps": n, "simulated_s": float(t[-1]), "window_trailing_m": [a, hi],
            "sigma_trailing_N": float(Ft[st].std()), "mean_trailing_N": float(Ft[st].mean()),
            "contact_loss_trailing_pct": float(100.0 * np.mean(F[st, 1] <= 0.0)),
            "sigma_leading_N": float(Fl[sl].std()), "mean_leading_N": float(Fl[sl].mean()),
            "contact_loss_leading_pct": float(100.0 * np.mean(F[sl, 0] <= 0.0)),
            "position_check_m": float(max(abs(pos[0] - x_le[-1]), abs(pos[1] - x_tr[-1]))),
            "model_s": t_model, "ms_per_step": 1e3 * t_steps / max(n, 1),
            "wall_s": time.perf_counter() - t_wall}


def _run_case(case: dict) -> dict:
    kw = {k: v for k, v in case.items() if k not in ("kind", "cost")}
    return (cosim_case if case["kind"] == "cosim" else monolithic_case)(**kw)


def _label(case: dict) -> str:
    if case["kind"] == "cosim":
        return f"co-sim {case['v_kmh']:g} km/h"
    return f"monolithic {case['v_kmh']:g} km/h L={case['L']:g} m"


def run_cases(cases: list[dict], jobs: int = 2, progress: bool = True) -> list[dict]:
    """Run the cases ({"kind": "cosim" | "monolithic", the arguments of :func:`cosim_case` or
    :func:`monolithic_case`, "cost": an estimate}) in a pool of ``jobs`` processes (spawned:
    every worker imports the models and loads its FMUs itself), the costliest first, with a
    progress bar over the completed runs on stderr. A run that raises gives
    {"status": "error", "message": ...}. Results in the order of ``cases``."""
    order = sorted(range(len(cases)), key=lambda i: -cases[i].get("cost", 0.0))
    out: list = [None] * len(cases)
    bar = tqdm(total=len(cases), desc="paper, dynamic runs", unit="run", file=sys.stderr,
               disable=not progress, dynamic_ncols=True)
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn"))
    try:
        futures = {pool.submit(_run_case, cases[i]): i for i in order}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                out[i] = fut.result()
            except Exception as exc:  # noqa: BLE001 -- reported in paper.json, the others go on
                out[i] = {"kind": cases[i]["kind"], "status": "error",
                          "message": f"{type(exc).__name__}: {exc}".splitlines()[0]}
            bar.set_postfix_str(f"{_label(cases[i])}: {out[i].get('wall_s', 0.0):.0f} s", refresh=False)
            bar.update(1)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    finally:
        bar.close()
    pool.shutdown(wait=True)
    return out
