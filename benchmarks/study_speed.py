"""The study runner's speed-up and overhead; prints JSON.

    python benchmarks/study_speed.py [--cases 8]

Runs one ASM2 speed sweep (``--cases`` speeds from 200 km/h in steps of 20 km/h, 20 s each)
three times: serially in this process, on 2 local worker processes, and on a 2-worker Dask
LocalCluster started for it. Reported for each: the wall time (from the call to the written
table, start-up of the workers included), the speed-up over the serial run, and the
overhead per case: (wall time x workers - the cases' own run times) / cases, i.e. what
scheduling, transfer and start-up add to each case.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from orchestrator.build import REPO_ROOT
from orchestrator.study import run_study


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=8)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        p = d / "study.toml"
        p.write_text(f'''base = "{REPO_ROOT / 'scenarios' / 'asm2_single.toml'}"
[[vary]]
name = "catenary.speed"
range = {{ start = 200, stop = {200 + 20 * (a.cases - 1)}, step = 20, unit = "km/h" }}
''')
        out = {"cases": a.cases, "runs": {}}
        for name, kw in (("serial", {}), ("processes_2", {"jobs": 2}), ("dask_local_2", {"dask_local": 2})):
            t0 = time.perf_counter()
            res = run_study(p, d / name, progress=False, **kw)
            wall = time.perf_counter() - t0
            own = sum(r["wall_time_s"] for r in res.rows)
            out["runs"][name] = {"wall_s": round(wall, 3), "workers": res.workers, "cases_run_s": round(own, 3),
                                 "overhead_per_case_s": round((wall * res.workers - own) / a.cases, 3),
                                 "completed": sum(r["status"] == "completed" for r in res.rows)}
        base = out["runs"]["serial"]["wall_s"]
        for r in out["runs"].values():
            r["speed_up"] = round(base / r["wall_s"], 3)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
