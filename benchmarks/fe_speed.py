"""Speed and memory of the FE catenary over the whole seed line; prints JSON.

    python benchmarks/fe_speed.py [--mesh-size M] [--quick] [--cases c1,c2,...]

Targets, on the seed line (30 spans, 300 km/h, dt = 1 ms, the whole line), iterative
coupling: one pantograph co-simulated at least twice as fast as real time on this 2-core
machine (simulated seconds >= 2 x wall seconds), two pantographs (L = 200 m) at least 1.5
times, and each co-simulation at most 1.15 times the wall time of the monolithic in-process
solver beside it, measured in the same run (the cost of FMI and of the coupling); set-up
under 10 s. Also reported: peak memory, and the cost of one banded triangular solve pair of
K_eff, the floor a step cannot go below.

Every case runs in its own Python process, so its peak memory (ru_maxrss) is its own.
"""
from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np

from catenary_model import max_mean_contact_force
from orchestrator.shipped import SCENARIO_DIR

V = 300 / 3.6  # m/s
F_M = float(max_mean_contact_force(300.0))  # N, Eq. 41
L_SEP = 200.0  # m
CASES = ("solve", "cosim_1", "monolithic_1", "cosim_2", "monolithic_2")


def _span(n_pan: int, quick: bool, line_length: float) -> tuple[float, float]:
    """(x_start, stop time): the trailing pantograph from 1 m past the first anchor until the
    leading one is 1 m short of the last (the whole line); --quick: 3 s."""
    x0 = 1.0
    far = line_length - 1.0 - (L_SEP if n_pan == 2 else 0.0)
    T = (far - x0) / V
    return x0, (3.0 if quick else np.floor(T * 1000) / 1000)


def case_solve(mesh: float, quick: bool) -> dict:
    from catenary_model.fe import FEDynamics, assemble, load_design
    t0 = time.perf_counter()
    m = assemble(load_design("seed"), mesh)
    D = FEDynamics(m, h=1e-3, v=V, x0=1.0, initial_forces=[F_M])
    setup = time.perf_counter() - t0
    b = np.random.default_rng(0).standard_normal(m.n_dof)
    n = 300 if quick else 2000
    t0 = time.perf_counter()
    for _ in range(n):
        D._lu.solve(b)
    solve = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for _ in range(n):
        m.K @ b
    matvec = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for k in range(n):
        D.set_inputs([F_M + 10 * np.sin(0.01 * k)])
        D.step(1e-3)
    step = (time.perf_counter() - t0) / n
    return {"n_dof": m.n_dof, "half_bandwidth": D._lu.bw, "local_window_m": round(D.window, 3),
            "setup_s": round(setup, 3), "banded_solve_ms": round(1e3 * solve, 4),
            "sparse_matvec_ms": round(1e3 * matvec, 4), "fe_step_ms": round(1e3 * step, 4),
            "fe_step_over_solve": round(step / solve, 2)}


def case_cosim(mesh: float, quick: bool, n_pan: int) -> dict:
    from catenary_model.fe import load_design
    from orchestrator.build import build_fmus
    from orchestrator.run import run_scenario
    from orchestrator.scenario import load_scenario
    fmu_dir = build_fmus(log=lambda *a, **k: None)["CatenaryFE"].parent
    x0, T = _span(n_pan, quick, load_design("seed").length)
    name = "fe_single.toml" if n_pan == 1 else "fe_double.toml"
    sc = load_scenario(SCENARIO_DIR / name)
    params = {"catenary.mesh_size": mesh, "catenary.x_start": x0, "catenary.F_mean": F_M}
    for p in sc.pantographs:
        params[f"{p.name}.F_static"] = F_M
    sc = sc.with_parameters(params).with_run(stop_time=T, error_estimate=False)
    res = run_scenario(sc, build_dir=fmu_dir, progress=False, write_plots=False)
    s = res.summary
    wall = s["wall_time_s"]
    return {"status": res.outcome.status, "simulated_s": T, "wall_s": round(wall, 3),
            "setup_s": round(s["setup_time_s"], 3),
            "stepping_s": round(wall - s["setup_time_s"], 3),
            "simulated_per_wall": round(T / wall, 3),
            "simulated_per_stepping_wall": round(T / (wall - s["setup_time_s"]), 3),
            "ms_per_step": round(1e3 * (wall - s["setup_time_s"]) / round(T / 1e-3), 4),
            "iterations_per_step": s["iterations_per_step"]}


def case_monolithic(mesh: float, quick: bool, n_pan: int) -> dict:
    from catenary_model.fe import FEMonolithic, assemble, load_design
    from pantograph_model.parameters import PantographParameters
    d = load_design("seed")
    x0, T = _span(n_pan, quick, d.length)
    t0 = time.perf_counter()
    m = assemble(d, mesh)
    S = FEMonolithic(m, PantographParameters(F_static=F_M), h=1e-3, v=V, x0=x0,
                     offsets=(L_SEP, 0.0) if n_pan == 2 else (0.0,))
    setup = time.perf_counter() - t0
    n = int(round(T / 1e-3))
    t0 = time.perf_counter()
    F_min = np.inf
    for _ in range(n):
        F_min = min(F_min, S.step(1e-3)[:n_pan].min())
    stepping = time.perf_counter() - t0
    return {"simulated_s": T, "setup_s": round(setup, 3), "stepping_s": round(stepping, 3),
            "wall_s": round(setup + stepping, 3), "simulated_per_wall": round(T / (setup + stepping), 3),
            "ms_per_step": round(1e3 * stepping / n, 4), "min_contact_force_N": round(float(F_min), 2)}


def run_case(case: str, mesh: float, quick: bool) -> dict:
    if case == "solve":
        out = case_solve(mesh, quick)
    elif case.startswith("cosim_"):
        out = case_cosim(mesh, quick, int(case[-1]))
    elif case.startswith("monolithic_"):
        out = case_monolithic(mesh, quick, int(case[-1]))
    else:
        raise SystemExit(f"fe_speed.py: error: unknown case {case!r}; cases are {', '.join(CASES)}")
    out["peak_memory_MiB"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mesh-size", type=float, default=None, help="element length [m] (default: the FMU's)")
    ap.add_argument("--quick", action="store_true", help="3 s of simulated time per case")
    ap.add_argument("--cases", default=",".join(CASES), help=f"comma-separated, from {', '.join(CASES)}")
    ap.add_argument("--one", help=argparse.SUPPRESS)  # internal: run one case in this process
    a = ap.parse_args(argv)
    if a.mesh_size is None:
        from catenary_model.fe import DEFAULT_MESH_SIZE
        a.mesh_size = DEFAULT_MESH_SIZE
    if a.one:
        print(json.dumps(run_case(a.one, a.mesh_size, a.quick)))
        return 0
    results = {}
    for case in a.cases.split(","):
        print(f"fe_speed: {case} ...", file=sys.stderr, flush=True)
        cmd = [sys.executable, __file__, "--one", case, "--mesh-size", str(a.mesh_size)] + (["--quick"] if a.quick else [])
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            results[case] = {"error": p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"exit {p.returncode}"}
        else:
            results[case] = json.loads(p.stdout.strip().splitlines()[-1])
    def rate(case):
        return results.get(case, {}).get("simulated_per_wall") or 0.0

    def over_monolithic(n):
        c, m = results.get(f"cosim_{n}", {}), results.get(f"monolithic_{n}", {})
        return round(c["wall_s"] / m["wall_s"], 3) if "wall_s" in c and "wall_s" in m else None
    ratios = {n: over_monolithic(n) for n in (1, 2)}
    out = {"line": "seed, 30 spans x 65 m, 300 km/h, dt = 1 ms, iterative coupling", "mesh_size_m": a.mesh_size,
           "quick": a.quick, "cases": results,
           "target_cosim_1_twice_real_time": {"simulated_per_wall": rate("cosim_1"), "met": rate("cosim_1") >= 2.0},
           "target_cosim_2_1.5x_real_time": {"simulated_per_wall": rate("cosim_2"), "met": rate("cosim_2") >= 1.5},
           "target_cosim_over_monolithic_wall_at_most_1.15": {
               "one_pantograph": ratios[1], "two_pantographs": ratios[2],
               "met": all(r is not None and r <= 1.15 for r in ratios.values())},
           "target_setup_under_10_s": {"max_setup_s": max((r.get("setup_s", 0) for r in results.values()), default=None),
                                       "met": all(r.get("setup_s", 0) < 10 for r in results.values())}}
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
