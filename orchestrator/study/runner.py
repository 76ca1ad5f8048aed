"""``run_study``: a study's cases run (or skipped when already done), written and tabled.

Output folder::

    cases/<key>/scenario.json   the resolved scenario (the FMUs named by file)
    cases/<key>/summary.json    the case's run summary (status, statistics, settings)
    cases/<key>/results.npz     its records
    cases.csv                   one row per case: the values, status, wall time, statistics
    study.json                  the study, its cases' keys, the failures
    *.png                       each statistic against each varied quantity

A case's key is the digest of its resolved scenario with its FMUs and input files named by
the digests of their bytes: running a study again skips the cases whose folder holds a
completed summary (``force`` reruns them). A failing case is recorded with its message and
the others go on.
"""
from __future__ import annotations

import csv
import json
import signal
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from pcosim_base import InputError

from ..build import resolve_fmus, source_digest
from ..cache import offer_fit_store
from ..output import OutputFolder
from .execute import Executor, blob_ref, digest, make_executor, make_task
from .spec import Study, StudyError, load_study

__all__ = ["run_study", "StudyResult", "STATISTICS"]

#: The statistics of each pantograph in the table: column suffix -> summary key.
STATISTICS = {"mean_N": "mean", "std_N": "std", "max_N": "max", "min_N": "min", "stat_max_N": "stat_max",
              "stat_min_N": "stat_min", "contact_loss_pct": "contact_loss_pct", "uplift_max_m": "uplift_max_m"}


@dataclass
class StudyResult:
    study: Study
    rows: list  # one dict per case, as in cases.csv
    failures: list  # (case, message)
    interrupted: bool
    out_dir: Path
    executor: str
    workers: int
    wall_time_s: float
    ran: int  # cases run now (the rest were done already)
    signal: int | None = None  # the signal that interrupted the study


def run_study(study: Study | str | Path, out_dir: str | Path, jobs: int = 1, scheduler: str | None = None,
              dask_local: int | None = None, force: bool = False, progress: bool | None = None,
              build_dir: str | Path | None = None, case_columns=None, executor: Executor | None = None,
              ) -> StudyResult:
    """Run every case of ``study`` not done yet into ``out_dir``; returns the table.

    ``jobs`` local worker processes (1: in this process), or a Dask cluster: ``scheduler`` its
    address, ``dask_local`` the workers of a LocalCluster started here; or an ``executor``
    made by the caller (see :func:`~.execute.make_executor`), left open for its further work.
    ``case_columns``: a function of a completed case's scenario giving further columns of its
    row (e.g. a closed form beside the co-simulation). Ctrl-C cancels the cases not started
    and keeps those finished."""
    st = study if isinstance(study, Study) else load_study(study)
    offer_fit_store()  # before the workers start: they inherit it
    if executor is not None:
        return _run(st, Path(out_dir), executor, force, progress, build_dir, case_columns)
    with make_executor(jobs, scheduler, dask_local) as ex:  # its workers start while the cases are prepared
        return _run(st, Path(out_dir), ex, force, progress, build_dir, case_columns)


def _shape(sc) -> tuple:
    """What :meth:`~orchestrator.scenario_model.Scenario.validate` checks of a scenario: the
    instances' FMUs and the names of the parameters they set, the connections, the
    pantographs' roles and the record; not the values, which alone differ between the cases of
    most studies."""
    return (tuple((i.name, str(i.fmu), tuple(sorted(i.parameters))) for i in sc.instances), tuple(sc.connections),
            tuple(sc.pantographs), tuple(sc.record))


def _run(st: Study, out: Path, executor: Executor, force: bool, progress, build_dir, case_columns) -> StudyResult:
    show = sys.stderr.isatty() if progress is None else progress
    paths = resolve_fmus(st.base, Path(build_dir) if build_dir else None)  # built once, for every case
    blobs: dict = {}
    cases, tasks, keys = _prepare(st, paths, blobs, show)
    with OutputFolder(out) as folder:
        done = {} if force else {k: s for k in set(keys) if (s := _finished(out / "cases" / k)) is not None}
        todo = [t for t, k in zip(tasks, keys) if k not in done]
        outcomes: dict[int, dict] = {}
        interrupted = False
        t0 = time.perf_counter()
        bar = _bar(len(todo), show)
        stop = _Stop()
        try:
            with stop:
                for o in executor.map_unordered(todo, blobs):
                    i = o["index"]
                    outcomes[i] = o
                    _write_case(out / "cases" / keys[i], cases[i], tasks[i], o)
                    bar.update(1)
                    if o["status"] == "interrupted":
                        raise KeyboardInterrupt
        except KeyboardInterrupt:
            interrupted = True
            executor.cancel()
        bar.close()
        wall = time.perf_counter() - t0
        rows, failures = [], []
        for c, k in zip(cases, keys):
            s = outcomes[c.index]["summary"] if c.index in outcomes else done.get(k)
            o = outcomes.get(c.index)
            status = (o["status"] if o else ("completed" if k in done else "not run"))
            message = (o["message"] if o else "")
            rows.append(_row(c, k, status, message, s, o["wall_time_s"] if o else None, case_columns))
            if status not in ("completed", "not run"):
                failures.append((c.index, f"case {c.index} ({_values_text(c.values)}): {status}: {message}"))
        folder.add("cases.csv", lambda p: _write_csv(p, rows))
        info = {"title": st.title, "study_file": str(st.path) if st.path else None, "base": str(st.base_path),
                "combine": st.combine, "varied": {v.name: list(v.values) for v in st.varied},
                "random": {"n": st.n_random, "seed": st.seed,
                           "parameters": [{"name": r.name, "distribution": r.distribution, **r.args}
                                          for r in st.random]},
                "derived": st.derived, "cases": len(cases), "ran": len(outcomes), "skipped": len(done),
                "executor": executor.name, "workers": executor.workers, "wall_time_s": wall,
                "interrupted": interrupted, "failures": [m for _, m in failures],
                "keys": keys}
        folder.add("study.json", lambda p: p.write_text(json.dumps(info, indent=2, default=float)))
        from .plots import study_figures
        for name, fig in study_figures(st, rows):
            folder.add(name, fig)
        folder.commit()
    return StudyResult(st, rows, failures, interrupted, out, executor.name, executor.workers, wall, len(outcomes),
                       stop.signal or (signal.SIGINT if interrupted else None))


#: Studies of at least this many cases show the progress of their preparation.
PREPARATION_BAR = 2000


def _prepare(st: Study, paths: dict, blobs: dict, show: bool) -> tuple[list, list, list]:
    """Every case, its task and its key, each case checked against the FMUs before any runs."""
    checked = set()
    cases, tasks, keys = [], [], []
    # an FMU of this build is known by the digest of its sources (a rebuild of the same sources
    # keeps the cases done), any other by the digest of its bytes
    refs = {name: blob_ref(Path(p), blobs) for name, p in paths.items()}
    known_as = {refs[name]: source_digest(p) or refs[name] for name, p in paths.items()}
    bar = _bar(len(st), show and len(st) >= PREPARATION_BAR, "preparing")
    for c in st.iter_cases():
        shape = _shape(c.scenario)
        if shape not in checked:  # what the check reads is that of a case checked already
            try:
                c.scenario.validate(paths)
            except InputError as exc:
                bar.close()
                raise StudyError(f"case {c.index} ({_values_text(c.values)}): {exc}") from None
            checked.add(shape)
        t = make_task(c.index, c.scenario, refs, blobs)
        ident = dict(t["scenario"], instances=[dict(i, fmu=known_as.get(i["fmu"], i["fmu"]))
                                               for i in t["scenario"]["instances"]])
        cases.append(c)
        tasks.append(t)
        keys.append(digest(json.dumps(ident, sort_keys=True, default=str).encode())[:16])
        bar.update(1)
    bar.close()
    return cases, tasks, keys


class _Stop:
    """SIGTERM and SIGHUP end a study as Ctrl-C does (the cases not started cancelled, the
    workers ended, the finished cases written): a KeyboardInterrupt where the client waits,
    with the signal kept. A case running in this process handles them itself."""

    SIGNALS = tuple(getattr(signal, n) for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n))

    def __init__(self):
        self.signal = None
        self._previous = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self._previous = {s: signal.signal(s, self._handle) for s in self.SIGNALS}
        return self

    def _handle(self, signum, frame):
        self.signal = self.signal or signum
        raise KeyboardInterrupt

    def __exit__(self, *exc):
        for s, previous in self._previous.items():
            signal.signal(s, previous)


def _values_text(values: dict) -> str:
    return ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in values.items())


def _finished(folder: Path):
    """The summary of a completed case in ``folder``, else None."""
    try:
        s = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    return s if s.get("status") == "completed" and (folder / "results.npz").is_file() else None


def _write_case(folder: Path, case, task: dict, o: dict) -> None:
    """The case's folder, written whole (its files renamed into place when all are written)."""
    with OutputFolder(folder, "case folder") as f:
        f.add("scenario.json", lambda p: p.write_text(json.dumps(task["scenario"], indent=2, default=str)))
        summary = dict(o["summary"] or {"status": o["status"], "message": o["message"]})
        summary["study_case"] = {"index": case.index, "values": case.values, "worker": o.get("worker"),
                                 "wall_time_s": o.get("wall_time_s")}
        summary["files"] = ["scenario.json", "summary.json"] + (["results.npz"] if o["npz"] is not None else [])
        if o["npz"] is not None:
            f.add("results.npz", lambda p: p.write_bytes(o["npz"]))
        f.add("summary.json", lambda p: p.write_text(json.dumps(summary, indent=2, default=float)))
        f.commit()


def _row(case, key: str, status: str, message: str, summary, wall, case_columns=None) -> dict:
    row = {"case": case.index, "key": key, **case.values, "status": status,
           "wall_time_s": wall if wall is not None else (summary or {}).get("wall_time_s"), "message": message}
    for name, st in ((summary or {}).get("pantographs") or {}).items():
        for col, k in STATISTICS.items():
            if k in st:
                row[f"{name}.{col}"] = st[k]
    if status == "completed" and case_columns is not None:
        row.update(case_columns(case.scenario))
    return row


def _write_csv(path: Path, rows: list) -> None:
    cols = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, cols)
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})


class _NoBar:
    def update(self, n):
        pass

    def close(self):
        pass


def _bar(total: int, show: bool, what: str | None = None):
    if not show or total == 0:
        return _NoBar()
    from tqdm import tqdm
    return tqdm(total=total, unit="case", file=sys.stderr, mininterval=0.5, desc=what)
