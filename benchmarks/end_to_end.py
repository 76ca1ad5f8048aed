"""What a run costs end to end, as a user starts it, beside what its simulation costs; prints JSON.

    python benchmarks/end_to_end.py [--pcosim EXE ...] [--repeat N] [--skip-fe]

Measured in one run, each a separate process started the way a user starts it:

* ``B``: a bare ``python -c "import numpy, scipy.linalg"`` with the Python beside ``EXE``
  (the unit of the targets: what any numerical Python program pays to start);
* ``help``: ``pcosim --help``;
* ``build``: ``pcosim build`` into an empty cache (once, for reference);
* ``runs``: ``pcosim run NAME --out DIR --no-progress`` of asm2_single and asm2_double with the
  pythonfmu FMUs and with ``--native``, and of fe_single (one run, unless ``--skip-fe``), every
  default on (error estimate, closed-form check, plots, CSV). Each case runs once first (its
  native FMUs exported into the cache: ``first_wall_s``), then REPEAT times; ``wall_s`` is the
  best of those, ``stepping_s`` the stepping time its ``summary.json`` reports
  (``wall_time_s``), ``fixed_s`` = wall - stepping and ``fixed_over_B`` its ratio to B. Where the
  summary has a ``timing`` block (set-up, stepping, error estimate, evaluation, writing), it is
  copied.

Targets: the fixed cost of asm2_single at most 2.5 B with the native FMUs and 3 B with the
pythonfmu FMUs; ``pcosim --help`` at most 1.5 B. Repeats of the different cases are interleaved,
so that a change of the machine's load meets them all. The cache is a temporary folder
(``PCOSIM_CACHE``), empty at the start. ``--pcosim`` measures another installation (e.g. a
virtual environment's ``bin/pcosim``; its Python is the one in the same folder); given more
than once, the installations are measured in the same run, their repeats interleaved, each
with a cache of its own, and the JSON has one block per installation.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: (name, scenario, extra arguments)
CASES = (("asm2_single_python", "asm2_single", ()), ("asm2_single_native", "asm2_single", ("--native",)),
         ("asm2_double_python", "asm2_double", ()), ("asm2_double_native", "asm2_double", ("--native",)))
FE_CASE = ("fe_single_python", "fe_single", ())
TARGETS = {"asm2_single_native": 2.5, "asm2_single_python": 3.0}
HELP_TARGET = 1.5


def timed(cmd: list[str], env: dict, cwd: Path) -> float:
    """The wall time of one command [s]; it must succeed."""
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed (exit {p.returncode}):\n{p.stderr[-2000:]}")
    return wall


def run_case(exe: str, scenario: str, extra, out: Path, env: dict, cwd: Path) -> dict:
    if out.exists():
        shutil.rmtree(out)
    wall = timed([exe, "run", scenario, "--out", str(out), "--no-progress", *extra], env, cwd)
    s = json.loads((out / "summary.json").read_text())
    res = {"wall_s": wall, "stepping_s": s["wall_time_s"], "simulated_s": s["simulated_time_s"]}
    if "timing" in s:
        res["timing"] = s["timing"]
    return res


def _block(exe: str, B: float, help_s: float, build_s: float, first: dict, runs: dict) -> dict:
    out_runs = {}
    for name, rs in runs.items():
        best = min(rs, key=lambda r: r["wall_s"] - r["stepping_s"])
        fixed = best["wall_s"] - best["stepping_s"]
        row = {"first_wall_s": round(first[name], 2), "wall_s": round(best["wall_s"], 2),
               "stepping_s": round(best["stepping_s"], 3), "fixed_s": round(fixed, 2),
               "fixed_over_B": round(fixed / B, 2), "simulated_s": best["simulated_s"],
               "real_time_whole_run": round(best["simulated_s"] / best["wall_s"], 2),
               "runs": len(rs)}
        if "timing" in best:
            row["timing"] = {k: (round(v, 3) if isinstance(v, float) else v) for k, v in best["timing"].items()}
        if name in TARGETS:
            row["target_fixed_over_B"] = TARGETS[name]
            row["met"] = fixed / B <= TARGETS[name]
        out_runs[name] = row
    return {"pcosim": exe, "B_s": round(B, 3),
            "help": {"wall_s": round(help_s, 3), "over_B": round(help_s / B, 2), "target_over_B": HELP_TARGET,
                     "met": help_s / B <= HELP_TARGET},
            "build_s": round(build_s, 2), "runs": out_runs}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pcosim", action="append", help="a pcosim command to measure (repeatable; default: "
                                                      "the one on PATH)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each case after the first (best taken)")
    ap.add_argument("--skip-fe", action="store_true", help="leave fe_single out (it takes minutes)")
    args = ap.parse_args()
    exes = [str(Path(e).absolute()) for e in (args.pcosim or [shutil.which("pcosim")])]
    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="pcosim_e2e_") as tmp:
        tmp = Path(tmp)
        cwd = tmp / "work"
        cwd.mkdir()
        envs, pythons = {}, {}
        for i, exe in enumerate(exes):
            envs[exe] = dict(os.environ, PCOSIM_CACHE=str(tmp / f"cache{i}"))
            py = Path(exe).parent / "python"
            pythons[exe] = str(py) if py.exists() else sys.executable
        B = {e: [] for e in exes}
        helps = {e: [] for e in exes}
        for _ in range(args.repeat + 2):
            for e in exes:
                B[e].append(timed([pythons[e], "-c", "import numpy, scipy.linalg"], envs[e], cwd))
                helps[e].append(timed([e, "--help"], envs[e], cwd))
        build = {e: timed([e, "build"], envs[e], cwd) for e in exes}
        cases = list(CASES)
        first = {e: {} for e in exes}
        runs = {e: {name: [] for name, _, _ in cases} for e in exes}
        for name, sc, extra in cases:
            for i, e in enumerate(exes):
                first[e][name] = run_case(e, sc, extra, cwd / f"{i}_{name}", envs[e], cwd)["wall_s"]
        for _ in range(args.repeat):
            for name, sc, extra in cases:
                for i, e in enumerate(exes):
                    runs[e][name].append(run_case(e, sc, extra, cwd / f"{i}_{name}", envs[e], cwd))
        if not args.skip_fe:
            name, sc, extra = FE_CASE
            for i, e in enumerate(exes):
                r = run_case(e, sc, extra, cwd / f"{i}_{name}", envs[e], cwd)
                first[e][name] = r["wall_s"]
                runs[e][name] = [r]
    blocks = [_block(e, min(B[e]), min(helps[e]), build[e], first[e], runs[e]) for e in exes]
    result = {"benchmark": "end_to_end",
              "machine": {"python": platform.python_version(), "platform": platform.platform(),
                          "cpus": os.cpu_count()},
              **(blocks[0] if len(blocks) == 1 else {"installations": blocks}),
              "benchmark_wall_s": round(time.perf_counter() - t_start, 1)}
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
