"""Running a study's cases: in this process, in local worker processes, or on Dask workers.

A case travels as a *task*: its resolved scenario as data, with every FMU and input file
named by the digest of its bytes; the bytes travel beside it (scattered once to each Dask
worker, handed once to each local process), so a worker needs pcosim installed and nothing
of the client's folders. :func:`run_task` runs one task on a worker and returns the case's
outcome (status, message, summary and the records as ``results.npz`` bytes) for the client
to write. A worker runs one case at a time.
"""
from __future__ import annotations

import atexit
import hashlib
import importlib
import os
import shutil
import tempfile
import threading
import time
from pathlib import Path

__all__ = ["digest", "make_task", "run_task", "Executor", "SerialExecutor", "ProcessExecutor", "DaskExecutor"]


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def make_task(index: int, scenario, fmu_paths: dict, blobs: dict) -> dict:
    """The task of case ``index``: the scenario's data with each instance's FMU and each
    parameter naming an existing file replaced by '@<digest>/<name>'; the bytes go into
    ``blobs`` (digest -> bytes, shared by all tasks)."""
    data = scenario.to_dict()
    for inst in data["instances"]:
        inst["fmu"] = _blob(Path(fmu_paths[inst["name"]]), blobs)
        for key, value in inst["parameters"].items():
            if isinstance(value, str) and value and not value.startswith("@"):
                p = Path(value) if Path(value).is_absolute() else scenario.base_dir / value
                if p.is_file():
                    inst["parameters"][key] = _blob(p, blobs)
    return {"index": index, "scenario": data}


def _blob(path: Path, blobs: dict) -> str:
    data = path.read_bytes()
    d = digest(data)
    blobs.setdefault(d, data)
    return f"@{d}/{path.name}"


_LOCK = threading.Lock()  # one case at a time per worker process
_ROOT = None


def _materialise(ref: str, blobs, root: Path) -> str:
    """The local path of a '@<digest>/<name>' reference, written once per worker."""
    d, name = ref[1:].split("/", 1)
    p = root / d[:16] / name
    if not p.exists():
        p.parent.mkdir(parents=True, exist_ok=True)
        tmp = p.with_name(f".{name}.{os.getpid()}")
        tmp.write_bytes(blobs[d])
        os.replace(tmp, p)
    return str(p)


def run_task(task: dict, blobs: dict) -> dict:
    """Run one case on this worker; never raises for the case's own failures."""
    from pantograph_model.base import InputError

    from ..run import run_scenario
    from ..scenario import parse_scenario
    global _ROOT
    with _LOCK:
        if _ROOT is None:  # this worker's copies of the FMUs and files, removed when it ends
            _ROOT = Path(tempfile.mkdtemp(prefix="pcosim-worker-"))
            atexit.register(shutil.rmtree, _ROOT, True)
        data = dict(task["scenario"])
        data["instances"] = [dict(i, parameters=dict(i["parameters"])) for i in data["instances"]]
        for inst in data["instances"]:
            inst["fmu"] = _materialise(inst["fmu"], blobs, _ROOT)
            for k, v in inst["parameters"].items():
                if isinstance(v, str) and v.startswith("@"):
                    inst["parameters"][k] = _materialise(v, blobs, _ROOT)
        t0 = time.perf_counter()
        out = {"index": task["index"], "status": "failed", "message": "", "summary": None, "npz": None,
               "worker": f"{os.uname().nodename}:{os.getpid()}"}
        with tempfile.TemporaryDirectory(dir=_ROOT) as d:
            try:
                sc = parse_scenario(data, base_dir=Path(d))
                res = run_scenario(sc, out_dir=Path(d) / "out", progress=False, write_plots=False)
                out.update(status=res.outcome.status, message=res.outcome.message, summary=res.summary,
                           npz=(Path(d) / "out" / "results.npz").read_bytes())
            except InputError as exc:
                out.update(status="refused", message=str(exc))
            except Exception as exc:  # a bug or an FMU's: recorded with the case, the study goes on
                out.update(status="failed", message=f"{type(exc).__name__}: {exc}")
        out["wall_time_s"] = time.perf_counter() - t0
        return out


class Executor:
    """Runs tasks; ``map_unordered`` yields outcomes as cases finish; ``cancel`` drops what has
    not started."""

    workers = 1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        pass


class SerialExecutor(Executor):
    """In this process, one case after the other."""

    name = "serial"

    def map_unordered(self, tasks, blobs):
        for t in tasks:
            yield run_task(t, blobs)

    def cancel(self) -> None:
        pass


def _init_worker(blobs):
    """A local worker's start: the FMUs' and files' bytes kept, the run's modules imported."""
    global _BLOBS
    _BLOBS = blobs
    importlib.import_module("orchestrator.run")  # imported while the other worker starts too


def _run_in_process(task):
    return run_task(task, _BLOBS)


class ProcessExecutor(Executor):
    """``jobs`` local worker processes (spawned: a clean interpreter each); the FMUs and files
    are handed to each process once, when it starts."""

    name = "processes"

    def __init__(self, jobs: int):
        self.workers = jobs
        self._pool = None
        self._futures = []

    def map_unordered(self, tasks, blobs):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed
        self._pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"),
                                         initializer=_init_worker, initargs=(blobs,))
        self._futures = [self._pool.submit(_run_in_process, t) for t in tasks]
        for f in as_completed(self._futures):
            if not f.cancelled():
                yield f.result()

    def cancel(self) -> None:
        for f in self._futures:
            f.cancel()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor(Executor):
    """A Dask cluster: ``scheduler`` its address, or ``local`` worker processes of a
    ``LocalCluster`` started here (one thread each). The FMUs and files are scattered once
    to every worker; the outcomes come back to this process."""

    name = "dask"

    def __init__(self, scheduler: str | None = None, local: int | None = None):
        try:
            from distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover - dask is a dependency
            from pantograph_model.base import InputError
            raise InputError("Dask is not installed: pip install 'dask[distributed]'") from None
        self._cluster = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="20s")
            except OSError as exc:
                from pantograph_model.base import InputError
                raise InputError(f"--scheduler {scheduler!r}: no Dask scheduler answers there ({exc})") from None
        else:
            self._cluster = LocalCluster(n_workers=local, threads_per_worker=1, processes=True,
                                         dashboard_address=None)
            self.client = Client(self._cluster)
        self.workers = max(1, len(self.client.scheduler_info()["workers"]))
        self._futures = []

    def map_unordered(self, tasks, blobs):
        from distributed import as_completed
        shared = self.client.scatter(blobs, broadcast=True)
        self._futures = [self.client.submit(run_task, t, shared, pure=False, key=f"pcosim-case-{t['index']}-"
                                            f"{digest(repr(t).encode())[:12]}") for t in tasks]
        for f in as_completed(self._futures):
            if not f.cancelled():
                yield f.result()

    def cancel(self) -> None:
        self.client.cancel(self._futures)

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()
