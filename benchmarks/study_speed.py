"""The study runner's speed-up and overhead; prints JSON.

    python benchmarks/study_speed.py [--cases 8] [--repeat 3]

Runs one ASM2 speed sweep (``--cases`` speeds from 200 km/h in steps of 20 km/h, 20 s each)
serially, on 2 local worker processes, and on a 2-worker Dask LocalCluster started for it,
each run in a fresh interpreter as ``pcosim study`` would be (the study runner imported
before the clock starts), the three in turn, ``--repeat`` times (this machine's speed drifts
from one minute to the next: each repetition's speed-up is over its own serial run). Reported for
each: the wall times (from the call to the written table, start-up of the workers
included), the speed-ups over the serial run (their median, smallest and largest), and the
overhead per case: (wall time x workers - the cases' own run times) / cases, i.e. what
scheduling, transfer and start-up add to each case; and the time the workers take to start
(until each has imported the run's modules, or the LocalCluster is up), which no case can
use.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path


MODES = (("serial", {}), ("processes_2", {"jobs": 2}), ("dask_local_2", {"dask_local": 2}))

_RUN = r"""
import json, sys, time
from orchestrator.study import run_study
t0 = time.perf_counter()
res = run_study(sys.argv[1], sys.argv[2], progress=False, **json.loads(sys.argv[3]))
wall = time.perf_counter() - t0
print(json.dumps({"wall_s": wall, "workers": res.workers, "cases_run_s": sum(r["wall_time_s"] for r in res.rows),
                  "completed": sum(r["status"] == "completed" for r in res.rows)}))
"""

_START = r"""
import json, time
from orchestrator.study.execute import DaskExecutor, ProcessExecutor
t = time.perf_counter()
with ProcessExecutor(2) as ex:
    ex.wait_until_started()
    processes = time.perf_counter() - t
    method = ex.start_method
t = time.perf_counter()
with DaskExecutor(local=2):
    dask = time.perf_counter() - t
print(json.dumps({"processes_2": round(processes, 3), "processes_start_method": method,
                  "dask_local_2": round(dask, 3)}))
"""


def _child(code: str, *args: str) -> dict:
    r = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        p = d / "study.toml"
        p.write_text(f'''base = "asm2_single"
[[vary]]
name = "catenary.speed"
range = {{ start = 200, stop = {200 + 20 * (a.cases - 1)}, step = 20, unit = "km/h" }}
''')
        reps = []
        for k in range(a.repeat):
            rep = {}
            for name, kw in MODES:
                r = _child(_RUN, str(p), str(d / f"{name}_{k}"), json.dumps(kw))
                r["overhead_per_case_s"] = (r["wall_s"] * r["workers"] - r["cases_run_s"]) / a.cases
                rep[name] = r
            for r in rep.values():
                r["speed_up"] = rep["serial"]["wall_s"] / r["wall_s"]
            reps.append(rep)
        out = {"cases": a.cases, "repeat": a.repeat, "runs": {}, "worker_start_s": _child(_START)}
        for name, _ in MODES:
            rows = [r[name] for r in reps]
            su = [r["speed_up"] for r in rows]
            out["runs"][name] = {
                "workers": rows[0]["workers"], "completed": min(r["completed"] for r in rows),
                "wall_s": [round(r["wall_s"], 3) for r in rows],
                "cases_run_s": [round(r["cases_run_s"], 3) for r in rows],
                "speed_up_median": round(statistics.median(su), 3), "speed_up_min": round(min(su), 3),
                "speed_up_max": round(max(su), 3),
                "overhead_per_case_s_median": round(statistics.median(r["overhead_per_case_s"] for r in rows), 3),
                "overhead_per_case_s_max": round(max(r["overhead_per_case_s"] for r in rows), 3)}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
