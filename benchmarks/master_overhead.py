"""Overhead of the co-simulation master per communication step, ours beside libcosim's.

    python benchmarks/master_overhead.py [--native-only]

Two trivial pythonfmu FMUs (benchmarks/trivial_fmus: a source ``y = 0.5 u + 1`` and a sink
``y = u``) connected in a loop are run for N_STEPS steps of 1 ms by

* our master: ``run_scenario`` of a scenario TOML naming the built FMU files, algorithms
  "jacobi" and "gauss-seidel" (its recorder stores both outputs every step);
* libcosim (libcosimpy): a fixed-step execution of the same FMU files with the same two
  connections, stepped by one ``step(N_STEPS)`` call, without and with a time-series
  observer of both outputs;
* bare: the two FMUs' ``fmi2DoStep`` called through fmpy's ctypes functions in a Python loop,
  no inputs or outputs exchanged - the FMU work every master has to pay.

Each figure is the best of REPEAT runs of the stepping alone (building, instantiation and
initialisation excluded), in microseconds per communication step. The master overhead is
total - bare. The bare loop includes the ctypes cost of the two calls (also measured, as
``ctypes_floor``: two calls of the FMU's C function ``fmi2GetTypesPlatform``, which does not
enter Python); our master pays that cost too, libcosim calls from C++ and does not, so
"overhead = total - bare" is exact for ours and, for libcosim, understates it by about
``ctypes_floor`` (``libcosim_overhead_upper`` adds it back). Everything is built into a
temporary folder; prints one JSON object.
"""
from __future__ import annotations

import json
import os
import platform
import tempfile
import time
from pathlib import Path

N_STEPS = 20_000
STEP = 1e-3  # s
STEP_NS = 1_000_000
REPEAT = 3

HERE = Path(__file__).resolve().parent
FMU_SCRIPTS = {"source": ("PcosimBenchSource", HERE / "trivial_fmus" / "pcosim_bench_source.py"),
               "sink": ("PcosimBenchSink", HERE / "trivial_fmus" / "pcosim_bench_sink.py")}
CONNECTIONS = [("source.y", "sink.u"), ("sink.y", "source.u")]


def build(out: Path) -> dict[str, Path]:
    """Both trivial FMUs, each bundling the FMU layer's package with its wrapper work-arounds
    only (``pin_globals``: pythonfmu 0.7's reference-count fault)."""
    import shutil

    from pythonfmu.builder import FmuBuilder

    from orchestrator.build import package_dir

    support = out / "stage" / "pcosim_fmus"
    support.mkdir(parents=True)
    for name in ("__init__.py", "wrapper.py"):
        shutil.copyfile(package_dir("pcosim_fmus") / name, support / name)
    paths = {}
    for inst, (cls, script) in FMU_SCRIPTS.items():
        dest = out / inst
        dest.mkdir(parents=True)
        fmu = FmuBuilder.build_FMU(script, dest=dest, project_files=[support], needsExecutionTool=False,
                                   canHandleVariableCommunicationStepSize=True)
        paths[inst] = Path(fmu)
        assert paths[inst].name == f"{cls}.fmu", paths[inst]
    return paths


def write_scenario(out: Path, paths: dict[str, Path]) -> Path:
    lines = ['title = "master overhead: two trivial FMUs in a loop"',
             "connections = [" + ", ".join(f'["{a}", "{b}"]' for a, b in CONNECTIONS) + "]",
             "", "[run]", f"stop_time = {N_STEPS * STEP!r}", f"step = {STEP!r}", "error_estimate = false", ""]
    for inst, path in paths.items():
        lines += ["[[instances]]", f'name = "{inst}"', f'fmu = "{path.as_posix()}"', ""]
    p = out / "overhead.toml"
    p.write_text("\n".join(lines))
    return p


def time_ours(scenario: Path, algorithm: str) -> tuple[float, float]:
    from orchestrator.run import run_scenario

    r = run_scenario(scenario, algorithm=algorithm, progress=False, write_plots=False)
    assert r.outcome.status == "completed" and r.outcome.steps == N_STEPS, r.outcome.message
    return r.outcome.wall_time, float(r.data["source.y"][-1])


def time_libcosim(paths: dict[str, Path], observe: bool) -> tuple[float, float | None]:
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    exe = CosimExecution.from_step_size(STEP_NS)
    slaves, index, refs = {}, {}, {}
    for inst, path in paths.items():
        slaves[inst] = CosimLocalSlave(str(path), inst)
        index[inst] = exe.add_local_slave(slaves[inst])
        assert index[inst] >= 0
        for v in exe.slave_variables(index[inst]):
            refs[f"{inst}.{v.name.decode()}"] = (index[inst], v.reference)
    for a, b in CONNECTIONS:
        assert exe.connect_real_variables(*refs[a], *refs[b]) == 0
    obs = None
    if observe:
        obs = CosimObserver.create_time_series(buffer_size=N_STEPS + 16)
        assert exe.add_observer(obs)
        for name in ("source.y", "sink.y"):
            assert obs.start_time_series(*refs[name], CosimVariableType.REAL)
    assert exe.step(1)  # libcosim initialises inside its first step: keep that out of the timing
    t0 = time.perf_counter()
    assert exe.step(N_STEPS - 1)
    wall = (time.perf_counter() - t0) * N_STEPS / (N_STEPS - 1)
    assert exe.status().current_time == N_STEPS * STEP_NS
    last = None
    if obs is not None:
        last = obs.time_series_real_samples(*refs["source.y"], from_step=N_STEPS, sample_count=1)[2][0]
    del exe, obs
    slaves.clear()
    return wall, last


def _instances(paths):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    out = []
    for inst, path in paths.items():
        md = read_model_description(str(path))
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=inst)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        out.append(fmu)
    return out


def time_bare(paths: dict[str, Path]) -> tuple[float, float]:
    """(two fmi2DoStep per step, two ctypes calls of a C-only FMU function per step) [s]."""
    fmus = _instances(paths)
    try:
        (c1, c2) = (f.component for f in fmus)
        (d1, d2) = (f._functions["fmi2DoStep"] for f in fmus)  # the bare ctypes functions
        t, h = 0.0, STEP
        t0 = time.perf_counter()
        for k in range(N_STEPS):
            t = k * h
            d1(c1, t, h, 1)
            d2(c2, t, h, 1)
        bare = time.perf_counter() - t0
        g1 = fmus[0]._functions["fmi2GetTypesPlatform"]
        g2 = fmus[1]._functions["fmi2GetTypesPlatform"]
        t0 = time.perf_counter()
        for k in range(N_STEPS):
            t = k * h
            g1()
            g2()
        floor = time.perf_counter() - t0
    finally:
        for f in fmus:
            f.terminate()
            f.freeInstance()
    return bare, floor


def native_block(tmp: Path) -> dict:
    """Per-step cost of our Jacobi and iterative coupling and of libcosim's Jacobi on the
    native FMUs of asm2_single, at its step."""
    from libcosimpy.CosimExecution import CosimExecution

    from orchestrator.build import resolve_fmus
    from orchestrator.native import native_scenario
    from orchestrator.run import run_scenario
    from orchestrator.scenario import load_scenario
    from orchestrator.shipped import SCENARIO_DIR
    from orchestrator.ssp import export_ssp

    sc = native_scenario(load_scenario(SCENARIO_DIR / "asm2_single.toml")).with_run(error_estimate=False)
    steps = round(sc.run.stop_time / sc.run.step)
    ssp = export_ssp(sc, tmp / "native.ssp", paths=resolve_fmus(sc))
    step_ns, stop_ns = round(sc.run.step * 1e9), round(sc.run.stop_time * 1e9)

    def ours(algorithm):
        r = run_scenario(sc.with_run(algorithm=algorithm), progress=False, write_plots=False)
        assert r.outcome.status == "completed" and r.outcome.steps == steps, r.outcome.message
        return r.outcome.wall_time / steps

    def libcosim():
        exe = CosimExecution.from_ssp_file(str(ssp), step_size=step_ns)
        assert exe.step(1)
        t0 = time.perf_counter()
        assert exe.simulate_until(stop_ns)
        wall = time.perf_counter() - t0
        del exe
        return wall / (steps - 1)

    runs = [(ours("jacobi"), ours("iterative"), libcosim()) for _ in range(REPEAT)]
    j, it, lc = (min(r[i] for r in runs) for i in range(3))
    us = lambda x: round(1e6 * x, 2)  # noqa: E731
    return {"scenario": "asm2_single, native FMUs", "step_s": sc.run.step, "steps": steps,
            "us_per_step": {"ours_jacobi": us(j), "ours_iterative": us(it), "libcosim_jacobi": us(lc)},
            "ours_jacobi_over_libcosim_jacobi": round(j / lc, 2), "target_jacobi_at_most": 1.0,
            "jacobi_met": j <= lc,
            "iterative_over_ours_jacobi": round(it / j, 2), "target_iterative_at_most": 2.5,
            "iterative_met": it <= 2.5 * j}


def best(fn, *args):
    runs = [fn(*args) for _ in range(REPEAT)]
    return min(r[0] for r in runs), runs[-1][1]


def main() -> None:
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--native-only", action="store_true", help="only the native FMUs' block")
    args = ap.parse_args()
    t_start = time.perf_counter()
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.WARNING)

    with tempfile.TemporaryDirectory(prefix="pcosim_overhead_") as tmp:
        tmp = Path(tmp)
        native = native_block(tmp)
        if args.native_only:
            print(json.dumps({"native": native, "cpus": os.cpu_count(),
                              "benchmark_wall_s": round(time.perf_counter() - t_start, 1)}, indent=2))
            return
        paths = build(tmp)
        scenario = write_scenario(tmp, paths)
        us = lambda s: round(1e6 * s / N_STEPS, 2)  # noqa: E731
        bare_runs = [time_bare(paths) for _ in range(REPEAT)]
        bare, floor = min(b for b, _ in bare_runs), min(f for _, f in bare_runs)
        # Jacobi and Gauss-Seidel interleaved, so that a change of the machine's load meets both
        runs = [(time_ours(scenario, "jacobi"), time_ours(scenario, "gauss-seidel")) for _ in range(REPEAT)]
        ours_j, y_j = min((j for j, _ in runs), key=lambda r: r[0])
        ours_gs, y_gs = min((g for _, g in runs), key=lambda r: r[0])
        lc, _ = best(time_libcosim, paths, False)
        lc_obs, y_lc = best(time_libcosim, paths, True)

    per_step = {"ours_jacobi": us(ours_j), "ours_gauss_seidel": us(ours_gs), "libcosim": us(lc),
                "libcosim_with_observer": us(lc_obs), "bare_fmi2DoStep_x2": us(bare), "ctypes_floor_x2": us(floor)}
    b = per_step["bare_fmi2DoStep_x2"]
    overhead = {"ours_jacobi": round(per_step["ours_jacobi"] - b, 2),
                "ours_gauss_seidel": round(per_step["ours_gauss_seidel"] - b, 2),
                "libcosim": round(per_step["libcosim"] - b, 2),
                "libcosim_with_observer": round(per_step["libcosim_with_observer"] - b, 2)}
    overhead["libcosim_overhead_upper"] = round(overhead["libcosim"] + per_step["ctypes_floor_x2"], 2)
    import fmpy
    import libcosimpy.__about__ as lc_about
    import pythonfmu
    out = {
        "what": "master overhead per communication step, two trivial pythonfmu FMUs in a loop",
        "n_steps": N_STEPS, "step_s": STEP, "timing": f"best of {REPEAT}, stepping only, microseconds per step",
        "us_per_step": per_step,
        "overhead_us_per_step": overhead,
        "ratio_libcosim_to_ours_jacobi_overhead": round(overhead["libcosim"] / overhead["ours_jacobi"], 2),
        "ours_over_libcosim": {"jacobi": round(overhead["ours_jacobi"] / overhead["libcosim"], 3),
                               "gauss_seidel": round(overhead["ours_gauss_seidel"] / overhead["libcosim"], 3)},
        "target_ours_over_libcosim_at_most": 0.2,
        "jacobi_over_gauss_seidel": round(overhead["ours_jacobi"] / overhead["ours_gauss_seidel"], 2),
        "ours_lower": overhead["ours_jacobi"] < overhead["libcosim"]
                      and overhead["ours_gauss_seidel"] < overhead["libcosim"],
        "final_source_y": {"ours_jacobi": y_j, "ours_gauss_seidel": y_gs, "libcosim": y_lc},
        "versions": {"python": platform.python_version(), "fmpy": fmpy.__version__,
                     "pythonfmu": pythonfmu.__version__, "libcosimpy": getattr(lc_about, "__version__", "?")},
        "native": native,
        "cpus": os.cpu_count(),
        "benchmark_wall_s": round(time.perf_counter() - t_start, 1),
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
