"""What the workers' environment costs the runs; prints JSON.

    python benchmarks/blas_threads.py [--repeat 3]

Each measurement runs in a fresh interpreter, the settings changed one at a time:

- ``cosim``: a 3 s co-simulation of ``scenarios/fe_single.toml`` and the 20 s ASM2
  scenario, with the BLAS threads left to OpenBLAS (one per core) and with the one thread
  that :func:`orchestrator.execution.blas_threads` sets while FMUs run (wall time of the run,
  the best of ``--repeat``), alone and with as many such interpreters at once as there are
  cores (as a study's local workers run);
- ``allocator``: the monolithic FE solver of ``pcosim paper`` (two pantographs, 350 km/h,
  1 ms steps) in ms per step, with glibc's defaults and with ``MALLOC_TRIM_THRESHOLD_=65536``
  as Dask's nanny sets it for its workers (which a LocalCluster started by pcosim leaves out).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

_COSIM = r'''
import json, sys, time
from contextlib import nullcontext
from dataclasses import replace
import orchestrator.run as run_module

from orchestrator.scenario import load_scenario
if sys.argv[1] == "default":
    run_module.blas_threads = nullcontext  # the library's own thread count
out = {}
for name, stop in (("fe_single", 3.0), ("asm2_single", 20.0)):
    sc = load_scenario(name).with_run(stop_time=stop)
    sc = replace(sc, evaluation=replace(sc.evaluation, start=0.5, end=stop - 0.5))
    best = float("inf")
    for _ in range(int(sys.argv[2])):
        t = time.perf_counter()
        run_module.run_scenario(sc, progress=False, write_plots=False)
        best = min(best, time.perf_counter() - t)
    out[name + "_s"] = round(best, 3)
print(json.dumps(out))
'''

_MONOLITHIC = r'''
import json
from orchestrator.apps.paper.runs import monolithic_case
from orchestrator.execution import blas_threads
with blas_threads():
    r = monolithic_case(350.0, 1200.0, 0.5)
print(json.dumps({"ms_per_step": round(r["ms_per_step"], 4), "steps": r["steps"]}))
'''


def _children(code: str, args=(), env=None, n: int = 1) -> list[dict]:
    """Run ``n`` interpreters at once; their JSON lines."""
    e = {k: v for k, v in os.environ.items() if not k.startswith(("MALLOC_", "OPENBLAS_", "OMP_", "MKL_"))}
    e.update(env or {})
    procs = [subprocess.Popen([sys.executable, "-c", code, *args], env=e, stdout=subprocess.PIPE, text=True)
             for _ in range(n)]
    outs = [p.communicate()[0] for p in procs]
    if any(p.returncode for p in procs):
        raise SystemExit(f"a measurement failed (exit {[p.returncode for p in procs]})")
    return [json.loads(o.strip().splitlines()[-1]) for o in outs]


def _child(code: str, args=(), env=None) -> dict:
    return _children(code, args, env)[0]


def _worst(rows: list[dict]) -> dict:
    return {k: max(r[k] for r in rows) for k in rows[0]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    n = os.cpu_count() or 1
    cosim = {}
    for label, k in (("alone", 1), (f"{n}_at_once", n)):
        default = _worst(_children(_COSIM, ("default", str(a.repeat)), n=k))
        one = _worst(_children(_COSIM, ("one", str(a.repeat)), n=k))
        cosim[label] = {"blas_default_threads": default, "blas_one_thread": one,
                        "speed_up": {q: round(default[q] / one[q], 3) for q in default}}
    glibc = _child(_MONOLITHIC)
    dask_trim = _child(_MONOLITHIC, env={"MALLOC_TRIM_THRESHOLD_": "65536"})
    out = {
        "cores": n,
        "cosim": cosim,
        "allocator": {"glibc_defaults": glibc, "malloc_trim_threshold_65536": dask_trim,
                      "slow_down": round(dask_trim["ms_per_step"] / glibc["ms_per_step"], 3)},
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
