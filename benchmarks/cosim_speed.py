"""Speed of the shipped ASM2 co-simulation scenarios with their default settings; prints JSON.

    python benchmarks/cosim_speed.py [--quick]

Target: the two-pantograph ASM2 scenario at least 60 times faster than real time.
Also: the cost of one FMU call of each kind, through fmpy, for the FMUs of the scenarios.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from catenary_model.realization import clear_fit_cache
from orchestrator.build import REPO_ROOT, build_fmus
from orchestrator.fmi import FmuInstance
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario


def call_costs(fmu_dir: Path, n: int = 3000) -> dict:
    out = {}
    for name, params, inputs, outputs in (
            ("Pantograph3Mass", {}, ["z_wire"], ["F_contact", "z_head"]),
            ("CatenaryASM2", {"n_pantographs": 2, "L": 200.0}, ["F_contact_1", "F_contact_2"],
             ["z_wire_1", "z_wire_2", "x_1", "x_2"])):
        inst = FmuInstance("bench", fmu_dir / f"{name}.fmu")
        inst.enter_initialization(0.0)
        inst.set_parameters(params)
        _, set_ = inst.real_accessor(inputs)
        get, _ = inst.real_accessor(outputs)
        set_([5.3] if name.startswith("Panto") else [150.0, 150.0])
        inst.exit_initialization()
        vals = [5.3] if name.startswith("Panto") else [150.0, 150.0]
        t0 = time.perf_counter()
        for k in range(n):
            inst.do_step(k * 1e-3, 1e-3)
        t1 = time.perf_counter()
        for k in range(n):
            set_(vals)
        t2 = time.perf_counter()
        for k in range(n):
            get()
        t3 = time.perf_counter()
        for k in range(n):
            inst.free_state(inst.get_state())
        t4 = time.perf_counter()
        s = inst.get_state()
        for k in range(n):
            inst.set_state(s)
        t5 = time.perf_counter()
        inst.close()
        us = lambda a, b: round(1e6 * (b - a) / n, 2)  # noqa: E731
        out[name] = {"doStep_us": us(t0, t1), "setReal_us": us(t1, t2), "getReal_us": us(t2, t3),
                     "getFMUstate+free_us": us(t3, t4), "setFMUstate_us": us(t4, t5)}
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="10 s of simulated time instead of the defaults")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir = Path(tmp)
        build_fmus(fmu_dir, log=None)
        result = {"fmu_calls": call_costs(fmu_dir)}
        for name in ("asm2_single", "asm2_double"):
            sc = load_scenario(REPO_ROOT / "scenarios" / f"{name}.toml")
            sc = sc.with_run(error_estimate=False)
            if args.quick:
                sc = sc.with_run(stop_time=10.0)
            clear_fit_cache()  # the set-up time includes fitting the receptances
            best, setups = None, []
            for _ in range(2):  # best of two: the first run in a process is often slower
                t0 = time.perf_counter()
                res = run_scenario(sc, build_dir=fmu_dir, progress=False)
                total = time.perf_counter() - t0
                setups.append(res.summary["setup_time_s"])  # the second run finds the fits cached
                if best is None or res.summary["wall_time_s"] < best[0].summary["wall_time_s"]:
                    best = (res, total)
            res, total = best
            s = res.summary
            result[name] = {
                "algorithm": s["settings"]["algorithm"], "step_s": s["settings"]["step_s"],
                "simulated_s": s["simulated_time_s"], "wall_s": round(s["wall_time_s"], 3),
                "setup_s_first_run": round(setups[0], 3), "setup_s_cached_fits": round(setups[1], 3),
                "total_s": round(total, 3),
                "us_per_step": round(1e6 * s["wall_time_s"] / max(1, s["steps"]), 1),
                "iterations_per_step": s["iterations_per_step"]["mean"],
                "real_time_factor": round(s["real_time_factor"], 2),
            }
        result["target"] = "asm2_double at least 60x faster than real time"
        result["met"] = result["asm2_double"]["real_time_factor"] >= 60.0
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
