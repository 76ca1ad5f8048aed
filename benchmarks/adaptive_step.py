"""The adaptive communication step against fixed steps: FMU steps needed for 1 % on the
contact force's largest harmonics; prints JSON.

    python benchmarks/adaptive_step.py [--cases asm2_single,fe_single] [--quick]

For each scenario: a reference run (iterative coupling at a fine fixed step), iterative runs
at a ladder of fixed steps and adaptive runs at a ladder of tolerances. Each run's error is
the largest relative error of the span harmonics of the contact force above 2 % of the
largest (as the error estimate's), over the evaluation window, against the reference at the
same samples: a fixed-step run's own, an adaptive run's record resampled by cubic splines
onto a uniform grid of ADAPTIVE_GRID_DIVISOR per the scenario's step.
"FMU steps" are the steps each FMU integrates (an adaptive run's rejected ones included),
not counting the coupling iterations' repeats, which are reported beside ("sweeps").
Reported: the best fixed step and the best tolerance that reach 1 %, with their counts.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from orchestrator.accuracy import HARMONIC_SHARE, force_measures
from orchestrator.build import build_fmus
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario
from orchestrator.shipped import SCENARIO_DIR

TARGET = 0.01  # relative error of the largest harmonics
ADAPTIVE_GRID_DIVISOR = 4  # an adaptive record is compared on a grid of the smallest fixed step / this
#                            (or of the reference step, if longer)
CASES = {
    # scenario: (stop time, evaluation start, span, reference step, fixed steps, tolerances)
    "asm2_single": (12.0, 6.0, 65.0, 0.000125, [0.008, 0.006, 0.005, 0.004, 0.003, 0.002],
                    [3e-3, 2.5e-3, 1e-3, 3e-4, 1e-4]),
    "fe_single": (6.0, 2.0, 65.0, 0.000125, [0.001, 0.00075, 0.0005, 0.000375, 0.00025],
                  [1e-3, 3e-4, 1e-4, 3e-5, 1e-5]),
}


def measures(res, grid: float, every: int = 1):
    """The error estimate's measures of a run: at every ``every``-th sample of a uniform
    record, or on a uniform grid of ``grid`` [s] by cubic splines."""
    from scipy.interpolate import CubicSpline
    sc, ev = res.scenario, res.scenario.evaluation
    role = sc.pantographs[0]
    t, F, x = res.time, res.data[role.force], res.data[role.position]
    d = np.diff(t)
    if d.max() - d.min() > 1e-9 * d.max():  # an adaptive record
        tg = np.arange(0.0, t[-1] + 1e-12, grid)
        t, F, x = tg, CubicSpline(t, F)(tg), CubicSpline(t, x)(tg)
        every = 1
    s = slice(None, None, every)
    return force_measures(t[s], F[s], x[s], ev.start, ev.end, ev.lowpass_hz, ev.span_length)


def error(m, ref) -> dict:
    h, hr = m["harmonics"], ref["harmonics"]
    big = np.abs(hr) > HARMONIC_SHARE * np.abs(hr).max()
    return {"harmonics": float(np.max(np.abs(h[big] - hr[big]) / np.abs(hr[big]))),
            "sigma": abs(m["sigma"] / ref["sigma"] - 1.0)}


def run_case(name: str, fmu_dir: Path, quick: bool) -> dict:
    stop, start, span, ref_step, steps, tols = CASES[name]
    if quick:
        steps, tols = steps[::2], tols[::2]
    sc = load_scenario(SCENARIO_DIR / f"{name}.toml").with_run(stop_time=stop, error_estimate=False)
    sc = sc.with_evaluation(start=start, end=None, span_length=span)
    grid = max(min(steps) / ADAPTIVE_GRID_DIVISOR, ref_step)

    def go(**run):
        t0 = time.perf_counter()
        res = run_scenario(sc.with_run(**run), build_dir=fmu_dir, progress=False, write_plots=False)
        assert res.outcome.status == "completed", res.outcome.message
        return res, time.perf_counter() - t0

    ref_res, _ = go(step=ref_step, algorithm="iterative")

    def ref(h):  # the reference at the samples of a record of step h
        return measures(ref_res, h, round(h / ref_step))
    fixed, adaptive = [], []
    for h in steps:
        res, wall = go(step=h, algorithm="iterative")
        s = res.summary
        fixed.append({"step_s": h, "fmu_steps": s["steps"], "sweeps": round(s["steps"] * s["iterations_per_step"]["mean"]),
                      "error": error(measures(res, h), ref(h)), "wall_s": round(wall, 2)})
        print(f"{name} fixed {h * 1e3:g} ms: {fixed[-1]}", file=sys.stderr, flush=True)
    for tol in tols:
        res, wall = go(step=steps[0], algorithm="adaptive", error_tolerance=tol)
        s = res.summary
        a = s["adaptive"]
        adaptive.append({"error_tolerance": tol, "fmu_steps": a["fmu_steps"], "rejected_steps": a["rejected_steps"],
                         "sweeps": round(a["accepted_steps"] * s["iterations_per_step"]["mean"]),
                         "steps_s": [a["smallest_step_s"], a["largest_step_s"]],
                         "error": error(measures(res, grid), ref(grid)), "wall_s": round(wall, 2)})
        print(f"{name} adaptive {tol:g}: {adaptive[-1]}", file=sys.stderr, flush=True)

    def best(rows):
        ok = [r for r in rows if r["error"]["harmonics"] <= TARGET]
        return min(ok, key=lambda r: r["fmu_steps"]) if ok else None
    bf, ba = best(fixed), best(adaptive)
    return {"stop_time_s": stop, "evaluation_from_s": start, "reference_step_s": ref_step, "fixed": fixed,
            "adaptive": adaptive, "best_fixed": bf, "best_adaptive": ba,
            "adaptive_needs_fewer_fmu_steps": bool(bf and ba and ba["fmu_steps"] < bf["fmu_steps"])}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--quick", action="store_true", help="every other step and tolerance")
    args = ap.parse_args()
    out = {"target_harmonic_error": TARGET}
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir = Path(tmp)
        build_fmus(fmu_dir, log=None)
        for name in args.cases.split(","):
            out[name] = run_case(name, fmu_dir, args.quick)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
