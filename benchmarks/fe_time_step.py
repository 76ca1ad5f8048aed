"""Time-step convergence of the FE co-simulation over the whole seed line; prints JSON.

    python benchmarks/fe_time_step.py [--steps 0.002,0.001,0.0005] [--quick]

The ``fe_single`` scenario (one pantograph, 300 km/h, iterative coupling) run over the whole
line at each communication step (the FE catenary's HHT step is the same), and for each: sigma of
the 20 Hz low-passed contact force over the scenario's evaluation window and the amplitudes
of the span harmonics of the force (those above 10 % of the largest), each beside the 1 ms
run. A step larger than 1 ms is acceptable for the speed targets only if sigma and every
one of those harmonics stay within 0.1 % of the 1 ms run ("acceptable" in the output).
--quick: 6 s of simulated time.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from orchestrator.build import build_fmus
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario
from orchestrator.stats import harmonics_of_record, lowpass
from orchestrator.shipped import SCENARIO_DIR

REFERENCE_STEP = 0.001
LIMIT = 1e-3  # relative change from the 1 ms run that a larger step may cause
HARMONICS = range(1, 16)


def measure(res) -> dict:
    sc = res.scenario
    ev = sc.evaluation
    role = sc.pantographs[0]
    t, F, x = res.time, res.data[role.force], res.data[role.position]
    sel = (t >= ev.start) & (t <= (ev.end if ev.end is not None else t[-1]))
    Fl = lowpass(t, F, ev.lowpass_hz)
    Fn, _ = harmonics_of_record(x[sel], F[sel], ev.span_length, list(HARMONICS))
    return {"sigma_N": float(np.std(Fl[sel])), "harmonics_N": np.abs(Fn).tolist(),
            "sweeps_per_step": res.summary["iterations_per_step"]["mean"],
            "wall_s": res.summary["wall_time_s"], "simulated_s": res.summary["simulated_time_s"]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", default="0.002,0.001,0.0005", help="communication steps [s], comma-separated")
    ap.add_argument("--quick", action="store_true", help="6 s of simulated time")
    args = ap.parse_args()
    steps = sorted({float(s) for s in args.steps.split(",")} | {REFERENCE_STEP}, reverse=True)
    sc0 = load_scenario(SCENARIO_DIR / "fe_single.toml")
    if args.quick:
        sc0 = sc0.with_run(stop_time=6.0).with_evaluation(start=2.0, end=6.0)
    runs = {}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir = Path(tmp)
        build_fmus(fmu_dir, log=None)
        for h in steps:
            runs[h] = measure(run_scenario(sc0.with_run(step=h), build_dir=fmu_dir, progress=False))
    ref = runs[REFERENCE_STEP]
    big = [i for i, a in enumerate(ref["harmonics_N"]) if a > 0.1 * max(ref["harmonics_N"])]
    rows = []
    for h, r in runs.items():
        d_sig = r["sigma_N"] / ref["sigma_N"] - 1.0
        d_har = max(abs(r["harmonics_N"][i] / ref["harmonics_N"][i] - 1.0) for i in big)
        rows.append({"step_s": h, "sigma_N": round(r["sigma_N"], 6), "sigma_change": d_sig,
                     "largest_harmonics": {str(HARMONICS[i]): round(r["harmonics_N"][i], 5) for i in big},
                     "harmonics_max_change": d_har, "sweeps_per_step": r["sweeps_per_step"],
                     "wall_s": round(r["wall_s"], 2), "simulated_s": r["simulated_s"],
                     "acceptable": bool(h <= REFERENCE_STEP or (abs(d_sig) <= LIMIT and d_har <= LIMIT))})
    print(json.dumps({"scenario": "fe_single" + (" (quick)" if args.quick else ""), "reference_step_s": REFERENCE_STEP,
                      "limit": LIMIT, "runs": rows, "total_wall_s": round(time.perf_counter() - t0, 1)}, indent=2))


if __name__ == "__main__":
    main()
