"""``pcosim study STUDY.toml --out DIR``: a sweep or a Monte Carlo study of a scenario."""
from __future__ import annotations

import sys

from ..study import run_study
from .closed_form import closed_form_columns

__all__ = ["cmd_study", "check_workers"]


def check_workers(a) -> None:
    """Refuse --jobs, --dask-local and --scheduler that cannot be used together or at all."""
    from pcosim_base import InputError
    if a.jobs < 1:
        raise InputError(f"--jobs must be an integer >= 1 (got {a.jobs})")
    if a.dask_local is not None and a.dask_local < 1:
        raise InputError(f"--dask-local must be an integer >= 1 (got {a.dask_local})")
    if a.dask_local is not None and a.scheduler:
        raise InputError(f"--dask-local {a.dask_local} and --scheduler {a.scheduler!r}: give one of them")


def cmd_study(a) -> int:
    """Run the study (ASM2 cases with the closed form's sigma beside); exit 0 when every case
    completed, 1 with the list of the failed ones, 128 + the signal when interrupted (130 for Ctrl-C, 143 for
    SIGTERM; the finished cases kept)."""
    check_workers(a)
    res = run_study(a.study, a.out, jobs=a.jobs, scheduler=a.scheduler, dask_local=a.dask_local, force=a.force,
                    progress=False if a.no_progress else None, build_dir=a.build_dir,
                    case_columns=closed_form_columns)
    done = sum(r["status"] == "completed" for r in res.rows)
    print(f"{res.study.title or a.study}: {len(res.rows)} cases, {done} completed ({res.ran} run now on "
          f"{res.workers} {res.executor} worker(s) in {res.wall_time_s:.1f} s); wrote cases.csv, study.json and "
          f"the plots to {res.out_dir}")
    for _, msg in res.failures:
        print(f"pcosim: failed: {msg}", file=sys.stderr)
    if res.interrupted:
        print("pcosim: interrupted: the cases not started were cancelled, the finished ones kept", file=sys.stderr)
        return 128 + int(res.signal or 2)
    return 1 if res.failures else 0
