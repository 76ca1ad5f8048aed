"""The study runner's speed-up and overhead; prints JSON.

    python benchmarks/study_speed.py [--cases 8] [--repeat 3]

Runs one ASM2 speed sweep (``--cases`` speeds from 200 km/h in steps of 20 km/h, 20 s each)
serially in this process, on 2 local worker processes, and on a 2-worker Dask LocalCluster
started for it, the three in turn, ``--repeat`` times (this machine's speed drifts from one
minute to the next: each repetition's speed-up is over its own serial run). Reported for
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
import tempfile
import time
from pathlib import Path

from orchestrator.build import REPO_ROOT
from orchestrator.study import run_study
from orchestrator.study.execute import DaskExecutor, ProcessExecutor

MODES = (("serial", {}), ("processes_2", {"jobs": 2}), ("dask_local_2", {"dask_local": 2}))


def _start_times() -> dict:
    t = time.perf_counter()
    with ProcessExecutor(2) as ex:
        for f in ex._futures:  # the start-up calls: done when each worker has imported the modules
            f.result()
        processes = time.perf_counter() - t
    t = time.perf_counter()
    with DaskExecutor(local=2):
        dask = time.perf_counter() - t
    return {"processes_2": round(processes, 3), "dask_local_2": round(dask, 3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        p = d / "study.toml"
        p.write_text(f'''base = "{REPO_ROOT / 'scenarios' / 'asm2_single.toml'}"
[[vary]]
name = "catenary.speed"
range = {{ start = 200, stop = {200 + 20 * (a.cases - 1)}, step = 20, unit = "km/h" }}
''')
        reps = []
        for k in range(a.repeat):
            rep = {}
            for name, kw in MODES:
                t0 = time.perf_counter()
                res = run_study(p, d / f"{name}_{k}", progress=False, **kw)
                wall = time.perf_counter() - t0
                own = sum(r["wall_time_s"] for r in res.rows)
                rep[name] = {"wall_s": wall, "workers": res.workers, "cases_run_s": own,
                             "overhead_per_case_s": (wall * res.workers - own) / a.cases,
                             "completed": sum(r["status"] == "completed" for r in res.rows)}
            for r in rep.values():
                r["speed_up"] = rep["serial"]["wall_s"] / r["wall_s"]
            reps.append(rep)
        out = {"cases": a.cases, "repeat": a.repeat, "runs": {}, "worker_start_s": _start_times()}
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
