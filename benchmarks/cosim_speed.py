"""Speed of the shipped ASM2 co-simulation scenarios with their default settings; prints JSON.

    python benchmarks/cosim_speed.py [--quick]

Measured:

* ``fmu_calls``: the cost of one FMU call of each kind (doStep, setReal, getReal,
  getFMUstate + free, setFMUstate), through ``orchestrator.fmi.FmuInstance``, for the
  pythonfmu Pantograph3Mass and CatenaryASM2 (two pantographs, L = 200 m);
  ``fmu_calls_native``: the same for the native FMUs exported with the same parameters, and
  ``speedup`` (Python cost / native cost of each call).
* ``asm2_single``, ``asm2_double``: each scenario in our master with its own settings (best
  of two runs), with the pythonfmu FMUs and, under ``native``, with the native FMUs swapped
  in (``native_scenario``); the native run's export time includes fitting the receptances.
* ``libcosim``: ``asm2_double`` exported as an SSP archive with the native FMUs, run in
  libcosim (fixed-step Jacobi, best of two runs) at the scenario's step and at 1 ms; and, for
  comparison, the archive with the pythonfmu FMUs (not with ``--quick``). The wall time is that of
  ``simulate_until`` alone: the archive's loading and libcosim's initialisation (done with
  the first step) are set-up, so the simulated time counted starts after one step.
* ``c_master``: the same native FMUs of ``asm2_double`` stepped by ``native_loop.c``, a
  fixed-step Jacobi master in C (compiled here; Linux), at the scenario's step: what the FMUs
  cost per step with no master overhead, and its ratio to libcosim's real-time factor.

Targets: ``asm2_double`` at least 60 times faster than real time in our master with the
pythonfmu FMUs; ``asm2_double`` with the native FMUs at least 1000 times faster than real
time in libcosim (at the scenario's step), where no Python runs per step.

``--quick`` simulates 10 s instead of the scenarios' stop times.
"""
from __future__ import annotations

import argparse
import importlib
import json
import tempfile
import subprocess
import sys
import time
from pathlib import Path

from catenary_model.realization import clear_fit_cache
from orchestrator.build import build_fmus, resolve_fmus
from orchestrator.fmi import FmuInstance
from orchestrator.native import export_native, native_scenario
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario
from orchestrator.ssp import export_ssp
from orchestrator.shipped import SCENARIO_DIR

#: The FMUs whose calls are timed: name, parameters, inputs and their values, outputs.
CALL_CASES = (
    ("Pantograph3Mass", {}, ["z_wire"], [5.3], ["F_contact", "z_head"]),
    ("CatenaryASM2", {"n_pantographs": 2, "L": 200.0}, ["F_contact_1", "F_contact_2"], [150.0, 150.0],
     ["z_wire_1", "z_wire_2", "x_1", "x_2"]),
)
LIBCOSIM_SCENARIO = "asm2_double"
LIBCOSIM_TARGET = 1000.0
LIBCOSIM_FINE_STEP = 0.001  # s: libcosim's Jacobi at a finer step than the scenario's


def _time_calls(path: Path, params: dict, inputs: list, values: list, outputs: list, n: int) -> dict:
    inst = FmuInstance("bench", path)
    inst.enter_initialization(0.0)
    inst.set_parameters(params)
    _, set_ = inst.real_accessor(inputs)
    get, _ = inst.real_accessor(outputs)
    set_(values)
    inst.exit_initialization()
    t0 = time.perf_counter()
    for k in range(n):
        inst.do_step(k * 1e-3, 1e-3)
    t1 = time.perf_counter()
    for k in range(n):
        set_(values)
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
    inst.free_state(s)
    inst.close()
    us = lambda a, b: round(1e6 * (b - a) / n, 3)  # noqa: E731
    return {"doStep_us": us(t0, t1), "setReal_us": us(t1, t2), "getReal_us": us(t2, t3),
            "getFMUstate+free_us": us(t3, t4), "setFMUstate_us": us(t4, t5)}


def call_costs(paths: dict[str, Path], n: int = 3000) -> dict:
    """{FMU: {call: µs}} for the FMU files ``paths`` ({name in CALL_CASES: file})."""
    return {name: _time_calls(paths[name], params, inputs, values, outputs, n)
            for name, params, inputs, values, outputs in CALL_CASES}


def native_call_fmus(out_dir: Path) -> dict[str, Path]:
    """The native FMUs of CALL_CASES, exported with the cases' parameters."""
    return {name: export_native(name, params, out_dir / name) for name, params, *_ in CALL_CASES}


def speedups(python: dict, native: dict) -> dict:
    """{FMU: {call: Python cost / native cost}}."""
    return {name: {call: round(cost / native[name][call], 1) if native[name][call] > 0 else None
                   for call, cost in calls.items()}
            for name, calls in python.items()}


def best_of_two(sc, build_dir: Path):
    """The faster of two runs (the first run in a process is often slower): the result, its
    total time and the set-up time of each run (the second run finds the fits cached)."""
    best, setups = None, []
    for _ in range(2):
        t0 = time.perf_counter()
        res = run_scenario(sc, build_dir=build_dir, progress=False)
        total = time.perf_counter() - t0
        setups.append(res.summary["setup_time_s"])
        if best is None or res.summary["wall_time_s"] < best[0].summary["wall_time_s"]:
            best = (res, total)
    return best[0], best[1], setups


def python_run(sc, fmu_dir: Path) -> dict:
    clear_fit_cache()  # the set-up time includes fitting the receptances
    res, total, setups = best_of_two(sc, fmu_dir)
    s = res.summary
    return {
        "algorithm": s["settings"]["algorithm"], "step_s": s["settings"]["step_s"],
        "simulated_s": s["simulated_time_s"], "wall_s": round(s["wall_time_s"], 3),
        "setup_s_first_run": round(setups[0], 3), "setup_s_cached_fits": round(setups[1], 3),
        "total_s": round(total, 3),
        "us_per_step": round(1e6 * s["wall_time_s"] / max(1, s["steps"]), 1),
        "iterations_per_step": s["iterations_per_step"]["mean"],
        "real_time_factor": round(s["real_time_factor"], 2),
    }


def native_run(sc, fmu_dir: Path, out_dir: Path, python: dict):
    """The scenario with the native FMUs in our master (same settings), beside the Python
    run ``python``; and the native scenario."""
    clear_fit_cache()  # the export time includes fitting the receptances
    t0 = time.perf_counter()
    nat = native_scenario(sc, out_dir)
    export = time.perf_counter() - t0
    res, total, setups = best_of_two(nat, fmu_dir)
    s = res.summary
    rtf = s["real_time_factor"]
    return {
        "export_s": round(export, 3), "wall_s": round(s["wall_time_s"], 4),
        "setup_s": round(min(setups), 4), "total_s": round(total, 3),
        "us_per_step": round(1e6 * s["wall_time_s"] / max(1, s["steps"]), 2),
        "iterations_per_step": s["iterations_per_step"]["mean"],
        "real_time_factor": round(rtf, 1),
        "real_time_factor_vs_python": round(rtf / python["real_time_factor"], 1),
    }, nat


def _libcosim_once(ssp: Path, step_ns: int, stop_ns: int) -> dict:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy._internal import get_last_error_message

    t0 = time.perf_counter()
    exe = CosimExecution.from_ssp_file(str(ssp), step_size=step_ns)
    if not exe.step(1):
        return {"error": get_last_error_message()}
    t1 = time.perf_counter()
    ok = exe.simulate_until(stop_ns)
    t2 = time.perf_counter()
    error = None if ok else get_last_error_message()
    del exe
    return {"setup_s": t1 - t0, "wall_s": t2 - t1, **({"error": error} if error is not None else {})}


def libcosim_run(ssp: Path, step_s: float, stop_s: float) -> dict:
    """Run the archive in libcosim at ``step_s`` until ``stop_s`` (best of two); time
    ``simulate_until`` after the first step (which initialises)."""
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.WARNING)
    step_ns, stop_ns = round(step_s * 1e9), round(stop_s * 1e9)
    runs = [_libcosim_once(ssp, step_ns, stop_ns) for _ in range(2)]
    failed = [r for r in runs if "error" in r]
    if failed:
        return {"step_s": step_s, "error": failed[0]["error"]}
    best = min(runs, key=lambda r: r["wall_s"])
    wall, simulated, steps = best["wall_s"], (stop_ns - step_ns) * 1e-9, (stop_ns - step_ns) // step_ns
    return {"step_s": step_s, "simulated_s": round(simulated, 6), "setup_s_first_run": round(runs[0]["setup_s"], 3),
            "wall_s": round(wall, 4), "us_per_step": round(1e6 * wall / max(1, steps), 2),
            "real_time_factor": round(simulated / wall, 1)}


def libcosim_block(sc, nat, fmu_dir: Path, out_dir: Path, with_python: bool) -> dict:
    """The native archive (and the Python one, if ``with_python``) in libcosim, at the
    scenario's step and at LIBCOSIM_FINE_STEP."""
    try:
        importlib.import_module("libcosimpy.CosimExecution")
    except (ImportError, OSError) as exc:
        return {"unavailable": f"libcosimpy cannot be imported: {exc}"}
    stop, steps = sc.run.stop_time, (sc.run.step, LIBCOSIM_FINE_STEP)
    ssp = export_ssp(nat, out_dir / "native.ssp", paths=resolve_fmus(nat))
    out = {"scenario": LIBCOSIM_SCENARIO, "algorithm": "jacobi (libcosim fixed step)",
           "native": {f"step_{h:g}": libcosim_run(ssp, h, stop) for h in steps}}
    if not with_python:
        out["python"] = "skipped (--quick)"
        return out
    ssp = export_ssp(sc, out_dir / "python.ssp", paths=resolve_fmus(sc, fmu_dir))
    out["python"] = {f"step_{h:g}": libcosim_run(ssp, h, stop) for h in steps}
    out["native_vs_python"] = {
        key: round(run["real_time_factor"] / out["python"][key]["real_time_factor"], 1)
        for key, run in out["native"].items() if "real_time_factor" in run and "real_time_factor" in out["python"][key]}
    return out


def c_master_block(nat, out_dir: Path) -> dict:
    """The native FMUs of ``nat`` (a catenary and its lumped pantographs) stepped by
    ``native_loop.c``, a fixed-step Jacobi master in C compiled here: the FMUs' own cost per
    step, beside libcosim's, with no master overhead to speak of."""
    import shutil
    import subprocess
    import zipfile

    from fmpy import read_model_description

    from orchestrator.native import fmi_headers

    cc = shutil.which("cc")
    if cc is None or not sys.platform.startswith("linux"):
        return {"unavailable": "needs a C compiler and dlopen (Linux)"}
    out_dir.mkdir(parents=True, exist_ok=True)
    exe = out_dir / "native_loop"
    subprocess.run([cc, "-std=c99", "-O2", f"-I{fmi_headers()[0].parent}", "-o", str(exe),
                    str(Path(__file__).with_name("native_loop.c")), "-ldl"], check=True)
    libs = {}
    for inst in nat.instances:
        unzip = out_dir / inst.name
        with zipfile.ZipFile(inst.fmu) as z:
            z.extractall(unzip)
        md = read_model_description(str(unzip))
        ident = md.coSimulation.modelIdentifier
        libs[inst.name] = (str(unzip / "binaries" / "linux64" / f"{ident}.so"), md.guid,
                           {v.name: v.valueReference for v in md.modelVariables})
    cat_lib, cat_guid, cat_vr = libs["catenary"]
    args = [str(exe), f"{nat.run.step!r}", f"{nat.run.stop_time!r}", cat_lib, cat_guid]
    roles = [(r, r.force.split(".", 1)[0]) for r in nat.pantographs]
    for i, _ in enumerate(roles):
        args += [str(cat_vr[f"F_contact_{i + 1}"]), str(cat_vr[f"z_wire_{i + 1}"])]
    args.append("--")
    for _, name in roles:
        lib, guid, vr = libs[name]
        args += [lib, guid, str(vr["z_wire"]), str(vr["F_contact"])]
    runs = [json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout) for _ in range(2)]
    best = min(runs, key=lambda r: r["wall_s"])
    return {"step_s": nat.run.step, "simulated_s": nat.run.stop_time, **best}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="10 s of simulated time instead of the defaults")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir, native_dir = Path(tmp) / "fmus", Path(tmp) / "native"
        build_fmus(fmu_dir, log=None)
        python_calls = call_costs({name: fmu_dir / f"{name}.fmu" for name, *_ in CALL_CASES})
        native_calls = call_costs(native_call_fmus(native_dir / "calls"))
        result = {"fmu_calls": python_calls,
                  "fmu_calls_native": {**native_calls, "speedup": speedups(python_calls, native_calls)}}
        scenarios = {}
        for name in ("asm2_single", "asm2_double"):
            sc = load_scenario(SCENARIO_DIR / f"{name}.toml")
            sc = sc.with_run(error_estimate=False)
            if args.quick:
                sc = sc.with_run(stop_time=10.0)
            result[name] = python_run(sc, fmu_dir)
            result[name]["native"], nat = native_run(sc, fmu_dir, native_dir / name, result[name])
            scenarios[name] = (sc, nat)
        result["target"] = "asm2_double at least 60x faster than real time"
        result["met"] = result["asm2_double"]["real_time_factor"] >= 60.0
        sc, nat = scenarios[LIBCOSIM_SCENARIO]
        lib = libcosim_block(sc, nat, fmu_dir, Path(tmp), with_python=not args.quick)
        result["libcosim"] = lib
        result["libcosim_target"] = (f"{LIBCOSIM_SCENARIO} with native FMUs at least {LIBCOSIM_TARGET:g}x real time "
                                     f"in libcosim")
        try:
            result["c_master"] = c_master_block(nat, Path(tmp) / "c_master")
        except (OSError, subprocess.CalledProcessError, ValueError) as exc:  # the rest is kept
            result["c_master"] = {"error": str(exc)}
        at_step = lib.get("native", {}).get(f"step_{sc.run.step:g}", {})
        if "real_time_factor" in at_step and "real_time_factor" in result["c_master"]:
            result["c_master"]["vs_libcosim"] = round(result["c_master"]["real_time_factor"] /
                                                      at_step["real_time_factor"], 1)
        result["libcosim_met"] = (at_step["real_time_factor"] >= LIBCOSIM_TARGET
                                  if "real_time_factor" in at_step and "error" not in at_step else None)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
