"""The FE runs of the dynamic part of ``pcosim paper``, on the study runner's workers (local
processes or a Dask cluster):

- the co-simulations of the shipped ``fe_single``, one per speed and share of the mean
  force of Eq. 41, are a study
  (:func:`cosim_study`) run by :func:`~orchestrator.study.run_study` into the output
  folder's ``dynamic_cases/`` (a second run skips the cases done); :func:`cosim_result`
  reads a case's summary and records back;
- the monolithic FE runs of two pantographs are tasks of :func:`monolithic_task` on the same
  workers (the models are built on the worker, nothing travels but the numbers).
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

import catenary_model as cm
from catenary_model.fe import FEMonolithic, assemble, load_design
from pantograph_model import PantographParameters

from ...shipped import SCENARIO_DIR
from ...execution import blas_threads
from ...stats import filtered_window, harmonics_of_record
from ...study import parse_study, run_study
from .reference import DYNAMIC, SCENARIO

__all__ = ["cosim_study", "cosim_result", "run_cosims", "monolithic_case", "monolithic_task", "run_monolithic"]

_WORKER_MODELS: dict = {}  # mesh size -> assembled FE model of the seed line, per worker process


def _worker_model(mesh: float):
    if mesh not in _WORKER_MODELS:
        _WORKER_MODELS[mesh] = assemble(load_design("seed"), mesh)
    return _WORKER_MODELS[mesh]


def cosim_study(speeds_kmh, mesh: float, levels=None):
    """The study of the co-simulations: the shipped ``fe_single`` (CatenaryFE +
    Pantograph3Mass FMUs, iterative coupling) at each speed [km/h] of ``speeds_kmh`` with the
    share of F_m of Eq. 41 at the same place in ``levels`` (default 1 for every case) on the
    catenary and as the pantograph's uplift, from x = 130 m until the pantograph reaches
    1820 m, evaluated while it is in [455, 1625] m (20 Hz zero-phase Butterworth of 4th order,
    the ideal band limit beside it), FE elements of ``mesh`` [m]. Returns (the study, its data
    as a study file holds it)."""
    D = DYNAMIC
    x0, x1 = D["x_start_m"], D["x_end_m"]
    a, b = D["window_m"]
    dt = D["dt_s"]
    levels = [1.0] * len(speeds_kmh) if levels is None else list(levels)
    F_mean = [float(share * cm.max_mean_contact_force(v)) for v, share in zip(speeds_kmh, levels)]  # Eq. 41
    data = {
        "title": "pcosim paper: FE co-simulations, sigma against speed and mean force (Figs. 14-16)",
        "base": SCENARIO,
        "combine": "zip",
        "vary": [{"name": "catenary.speed", "values": [v / 3.6 for v in speeds_kmh]},  # m/s
                 {"name": "catenary.F_mean", "values": F_mean}],
        "derived": {
            "pantograph.F_static": "catenary.F_mean",
            "catenary.x_start": repr(x0),
            "catenary.mesh_size": repr(float(mesh)),
            "run.step": repr(dt),
            # a whole number of steps from x_start to x_end
            "run.stop_time": f"round(round(({x1!r} - {x0!r}) / catenary.speed / {dt!r}) * {dt!r}, 9)",
            "evaluation.start": f"({a!r} - {x0!r}) / catenary.speed",
            "evaluation.end": f"({b!r} - {x0!r}) / catenary.speed",
            "evaluation.lowpass_hz": repr(D["lowpass_hz"]),
            "evaluation.filter_order": repr(D["filter_order"]),
        },
    }
    return parse_study(data, SCENARIO_DIR, where="pcosim paper's co-simulation study"), data


def cosim_result(row: dict, folder: Path, harmonics=None, span_length: float | None = None) -> dict:
    """A co-simulation's numbers from its row of the study's table and its case folder:
    statistics over the window (sigma both ways: ``std_ideal``, the band limit below 20 Hz,
    and ``std_butterworth``; ``std`` is the latter), settings and timings; with ``harmonics``
    (harmonic numbers of the span, ``span_length`` [m], default the seed line's) also the FE
    force's harmonics over the window (full rate) and its low-passed records there (every
    ``record_decimation``-th step): ``F_lp`` by the Butterworth, ``F_ideal`` band-limited."""
    D = DYNAMIC
    v = row["catenary.speed"]
    v_kmh = float(round(v * 3.6, 9))
    out = {"kind": "cosim", "v_kmh": v_kmh, "F_mean_N": row["catenary.F_mean"],
           "force_level": float(round(row["catenary.F_mean"] / float(cm.max_mean_contact_force(v_kmh)), 9)),
           "status": row["status"], "message": row["message"]}
    try:
        summ = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return out
    sett = summ.get("settings", {})
    out.update({"steps": int(summ.get("steps", 0)), "simulated_s": float(summ.get("simulated_time_s", 0.0)),
                "stop_time_s": row["run.stop_time"], "window_s": [row["evaluation.start"], row["evaluation.end"]],
                "algorithm": sett.get("algorithm"), "tolerance": sett.get("tolerance"),
                "iterations_per_step": summ.get("iterations_per_step"),
                "run_wall_s": summ.get("wall_time_s"), "setup_s": summ.get("setup_time_s"),
                "wall_s": (summ.get("study_case") or {}).get("wall_time_s")})
    st = (summ.get("pantographs") or {}).get("pantograph", {})
    for key in ("std", "std_ideal", "std_butterworth", "filter", "mean", "max", "min", "contact_loss_pct",
                "uplift_max_m", "window_check"):
        out[key] = st.get(key)
    if harmonics is not None and (folder / "results.npz").is_file():
        with np.load(folder / "results.npz") as z:
            t, x, F = z["time"], z["catenary.x_1"], z["pantograph.F_contact"]
        if t.size > 8:
            a, b = D["window_m"]
            sel = (x >= a) & (x <= b)
            span = load_design("seed").span_length if span_length is None else span_length
            Fn, F0 = harmonics_of_record(x[sel], F[sel], span, harmonics)
            dec = D["record_decimation"]
            out["harmonics"] = {"n": [int(k) for k in harmonics], "F_n": Fn, "mean_N": float(F0)}
            lp, order = D["lowpass_hz"], D["filter_order"]
            out["record"] = {"x": x[sel][::dec].copy(),
                             "F_lp": filtered_window(t, F, sel, lp, "butterworth", order)[::dec].copy(),
                             "F_ideal": filtered_window(t, F, sel, lp, "ideal")[::dec].copy(),
                             "decimation": dec}
            out["x_speed_check_m"] = float(np.max(np.abs(x - (D["x_start_m"] + v * t))))  # x_1 = x_start + v t
    return out


def run_cosims(cases, mesh: float, harmonics: dict, span: float, out_dir: Path, executor,
               progress: bool) -> tuple[dict, object]:
    """Run the co-simulation study of ``cases`` ((speed [km/h], share of F_m) pairs) on
    ``executor`` into ``out_dir``; ({(speed, share): numbers}, the study's result).
    ``harmonics``: {speed: harmonic numbers} for the detail speeds (their runs at 100 %)."""
    cases = [(float(v), float(level)) for v, level in cases]
    study, _ = cosim_study([v for v, _ in cases], mesh, [level for _, level in cases])
    res = run_study(study, out_dir, executor=executor, progress=progress)
    if res.interrupted:  # the finished cases are kept in out_dir
        raise KeyboardInterrupt
    cos = {}
    for (v, level), row in zip(cases, res.rows):
        h = harmonics.get(v) if level == 1.0 else None
        cos[(v, level)] = cosim_result(row, out_dir / "cases" / row["key"], h, span)
    return cos, res


def monolithic_case(v_kmh: float, L: float, mesh: float) -> dict:
    """Two pantographs L apart on the FE seed line, the in-process monolithic solver
    (:class:`catenary_model.fe_monolithic.FEMonolithic`, HHT, 1 ms): the trailing one from
    x = 130 m, the leading one from 130 + L m until it reaches 1820 m; the trailing one's
    sigma of the 20 Hz low-passed force over its positions in [455, min(1625, 1820 - L)] m
    (and the leading one's over [455, 1625] m): by the zero-phase Butterworth
    (``sigma_trailing_N``, ``sigma_leading_N``) and the ideal band limit (``..._ideal_N``)."""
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
    lp, order = D["lowpass_hz"], D["filter_order"]
    st, sl = (x_tr >= a) & (x_tr <= hi), (x_le >= a) & (x_le <= b)
    Ft, Fl = (filtered_window(t, F[:, 1], st, lp, "butterworth", order),
              filtered_window(t, F[:, 0], sl, lp, "butterworth", order))
    Ft_i, Fl_i = filtered_window(t, F[:, 1], st, lp, "ideal"), filtered_window(t, F[:, 0], sl, lp, "ideal")
    return {"kind": "monolithic", "v_kmh": float(v_kmh), "L_m": float(L), "F_mean_N": Fm, "status": "completed",
            "steps": n, "simulated_s": float(t[-1]), "window_trailing_m": [a, hi],
            "sigma_trailing_N": float(Ft.std()), "mean_trailing_N": float(Ft.mean()),
            "sigma_trailing_ideal_N": float(Ft_i.std()),
            "contact_loss_trailing_pct": float(100.0 * np.mean(F[st, 1] <= 0.0)),
            "sigma_leading_N": float(Fl.std()), "mean_leading_N": float(Fl.mean()),
            "sigma_leading_ideal_N": float(Fl_i.std()),
            "contact_loss_leading_pct": float(100.0 * np.mean(F[sl, 0] <= 0.0)),
            "position_check_m": float(max(abs(pos[0] - x_le[-1]), abs(pos[1] - x_tr[-1]))),
            "model_s": t_model, "ms_per_step": 1e3 * t_steps / max(n, 1),
            "wall_s": time.perf_counter() - t_wall}


def monolithic_task(task: dict, blobs: dict) -> dict:
    """A worker's run of :func:`monolithic_case` for ``task`` ({index, v_kmh, L, mesh}); a run
    that raises gives {"status": "error", "message": ...}."""
    try:
        with blas_threads():
            out = monolithic_case(task["v_kmh"], task["L"], task["mesh"])
    except Exception as exc:  # noqa: BLE001 -- reported in paper.json, the others go on
        out = {"kind": "monolithic", "v_kmh": task["v_kmh"], "L_m": task["L"], "status": "error",
               "message": f"{type(exc).__name__}: {exc}".splitlines()[0]}
    out["index"] = task["index"]
    return out


def run_monolithic(cases: list[tuple[float, float]], mesh: float, executor, progress: bool) -> dict:
    """The monolithic runs of ``cases`` ((speed [km/h], L [m]) pairs) on ``executor``, the
    longest first, with a progress bar on stderr: {(speed, L): numbers}."""
    x0, x1 = DYNAMIC["x_start_m"], DYNAMIC["x_end_m"]
    tasks = [{"index": i, "v_kmh": float(v), "L": float(L), "mesh": float(mesh)} for i, (v, L) in enumerate(cases)]
    tasks.sort(key=lambda t: -(x1 - x0 - t["L"]) / t["v_kmh"])
    out: dict = {}
    bar = tqdm(total=len(tasks), desc="paper, monolithic runs", unit="run", file=sys.stderr,
               disable=not progress, dynamic_ncols=True)
    try:
        for r in executor.map_unordered(tasks, {}, fn=monolithic_task):
            v, L = cases[r.pop("index")]
            out[(float(v), float(L))] = r
            bar.set_postfix_str(f"{v:g} km/h L={L:g} m: {r.get('wall_s', 0.0):.0f} s", refresh=False)
            bar.update(1)
    except BaseException:
        executor.cancel()
        raise
    finally:
        bar.close()
    return out
