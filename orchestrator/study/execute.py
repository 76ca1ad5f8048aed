"""Running a study's cases: in this process, in local worker processes, or on Dask workers.

A case travels as a *task*: its resolved scenario as data, with every FMU and input file
named by the digest of its bytes; the bytes travel beside it (scattered once to each Dask
worker; written once to a folder of the executor's that the local processes of this machine
read), so a Dask worker needs pcosim installed and nothing of the client's folders.
:func:`run_task` runs one task on a worker and returns the case's outcome (status, message,
summary and the records as ``results.npz`` bytes) for the client to write. A worker runs one
task at a time.

An executor runs any module-level function ``fn(task, blobs)`` over tasks (dicts with an
``"index"``) the same way, so other batches of runs (e.g. ``pcosim paper``'s) share its
workers. Its workers start when it is made, while the client prepares the tasks.
"""
from __future__ import annotations

import atexit
import hashlib
import importlib
import os
import shutil
import signal
import tempfile
import threading
import time
from pathlib import Path

from .workers import RUNS_PER_CASE, LocalWorkers

__all__ = ["digest", "make_task", "blob_ref", "run_task", "make_executor", "start_method", "Executor", "SerialExecutor",
           "ProcessExecutor",
           "DaskExecutor", "WARM_MODULES", "LOCAL_WORKER_ENVIRON"]

#: What a local worker imports when it starts, before its first task: the run's modules.
WARM_MODULES = ("orchestrator.run", "fmpy.model_description")


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def make_task(index: int, scenario, fmus: dict, blobs: dict) -> dict:
    """The task of case ``index``: the scenario's data with each instance's FMU and each
    parameter naming an existing file replaced by '@<digest>/<name>'; the bytes go into
    ``blobs`` (digest -> bytes, shared by all tasks). ``fmus``: each instance's FMU file, or
    its reference made already (by :func:`blob_ref`, for the many cases of one study)."""
    data = scenario.to_dict()
    refs = []
    for inst in data["instances"]:
        f = fmus[inst["name"]]
        inst["fmu"] = f if isinstance(f, str) and f.startswith("@") else blob_ref(Path(f), blobs)
        refs.append(inst["fmu"])
        for key, value in inst["parameters"].items():
            if isinstance(value, str) and value and not value.startswith("@"):
                p = Path(value) if Path(value).is_absolute() else scenario.base_dir / value
                if p.is_file():
                    inst["parameters"][key] = blob_ref(p, blobs)
                    refs.append(inst["parameters"][key])
    return {"index": index, "scenario": data, "refs": refs}


def blob_ref(path: Path, blobs: dict) -> str:
    """'@<digest>/<name>' of a file, its bytes put into ``blobs``; a file read before (the same
    path, size and modification time) whose bytes are there is not read and hashed again, as
    every case of a study names the same FMUs."""
    st = path.stat()
    key = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    d = _DIGESTS.get(key)
    if d is None or d not in blobs:
        data = path.read_bytes()
        d = digest(data)
        blobs.setdefault(d, data)
        _DIGESTS[key] = d
    return f"@{d}/{path.name}"


#: the digest of each file :func:`blob_ref` has read, by (path, size, modification time)
_DIGESTS: dict = {}


_LOCK = threading.Lock()  # one case at a time per worker process
_ROOT = None  # where this worker keeps the FMUs and files


def _worker_root() -> Path:
    global _ROOT
    if _ROOT is None:  # this worker's copies of the FMUs and files, removed when it ends
        _ROOT = Path(tempfile.mkdtemp(prefix="pcosim-worker-"))
        atexit.register(shutil.rmtree, _ROOT, True)
    return _ROOT


def _digest_of(ref: str) -> str:
    return ref[1:].split("/", 1)[0]


def _materialise(ref: str, blobs, root: Path) -> str:
    """The local path of a '@<digest>/<name>' reference, written once per worker."""
    d, name = _digest_of(ref), ref.split("/", 1)[1]
    p = root / d[:16] / name
    if not p.exists():
        p.parent.mkdir(parents=True, exist_ok=True)
        tmp = p.with_name(f".{name}.{os.getpid()}")
        tmp.write_bytes(blobs[d])
        os.replace(tmp, p)
    return str(p)


def run_task(task: dict, blobs: dict) -> dict:
    """Run one case on this worker; never raises for the case's own failures."""
    from pcosim_base import InputError

    from ..run import run_scenario
    from ..scenario import parse_scenario
    with _LOCK:
        root = _worker_root()
        data = dict(task["scenario"])
        data["instances"] = [dict(i, parameters=dict(i["parameters"])) for i in data["instances"]]
        for inst in data["instances"]:
            inst["fmu"] = _materialise(inst["fmu"], blobs, root)
            for k, v in inst["parameters"].items():
                if isinstance(v, str) and v.startswith("@"):
                    inst["parameters"][k] = _materialise(v, blobs, root)
        t0 = time.perf_counter()
        out = {"index": task["index"], "status": "failed", "message": "", "summary": None, "npz": None,
               "worker": f"{os.uname().nodename}:{os.getpid()}"}
        with tempfile.TemporaryDirectory(dir=root) as d:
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


def make_executor(jobs: int = 1, scheduler: str | None = None, dask_local: int | None = None) -> "Executor":
    """A Dask cluster's (``scheduler``'s address, or ``dask_local`` workers started here),
    ``jobs`` local processes, or this process (``jobs`` = 1)."""
    if scheduler or dask_local:
        return DaskExecutor(scheduler, dask_local)
    return ProcessExecutor(jobs) if jobs > 1 else SerialExecutor()


class Executor:
    """Runs ``fn(task, blobs)`` over tasks; ``map_unordered`` yields the outcomes as they
    finish; ``cancel`` drops what has not started."""

    workers = 1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        pass


class SerialExecutor(Executor):
    """In this process, one task after the other."""

    name = "serial"

    def map_unordered(self, tasks, blobs, fn=run_task):
        for t in tasks:
            yield fn(t, blobs)

    def cancel(self) -> None:
        pass


def _init_worker(root: str):
    """A local worker's start: the executor's folder of FMUs and files, the run's modules
    imported. Ctrl-C, which a terminal sends to the client and its workers alike, is the
    client's to act on: an idle worker ignores it (a KeyboardInterrupt while it waits for a
    task would leave the pool's queue locked), a running case still ends on it (the run's
    own handler, :class:`~orchestrator.execution.Interrupts`)."""
    global _ROOT
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _ROOT = Path(root)
    for m in WARM_MODULES:
        importlib.import_module(m)


def start_method() -> str:
    """How local workers start: 'fork' where the platform has it and this process runs a
    single thread (the copy is then consistent, and a worker starts in milliseconds with
    the client's modules imported), else 'spawn' (a fresh interpreter that imports the
    run's modules anew)."""
    import multiprocessing
    if "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1:
        return "fork"
    return "spawn"


class ProcessExecutor(Executor):
    """``jobs`` local worker processes (started as :func:`start_method` says), started now
    (:class:`~.workers.LocalWorkers`: a worker's death costs only its case, run once more).
    The FMUs and files are written once to a folder of the executor's, which the workers read.
    After :meth:`cancel`, closing ends the workers (SIGTERM: a running case ends between FMU
    calls) instead of waiting for the tasks they hold."""

    name = "processes"
    _cancelled = False
    STOP_TIMEOUT_S = 60.0  # after SIGTERM, how long a worker may take before it is killed

    def __init__(self, jobs: int):
        import multiprocessing
        self.workers = jobs
        self.start_method = start_method()
        self._root = Path(tempfile.mkdtemp(prefix="pcosim-blobs-"))
        self._pool = LocalWorkers(jobs, multiprocessing.get_context(self.start_method), _init_worker,
                                  (str(self._root),))

    def wait_until_started(self) -> list[int]:
        """Wait until every worker has started (its modules imported); their process ids."""
        return self._pool.pids()

    def map_unordered(self, tasks, blobs, fn=run_task):
        for t in tasks:
            for ref in t.get("refs", ()):
                _materialise(ref, blobs, self._root)
        yield from self._pool.map_unordered(fn, tasks, _died)

    def cancel(self) -> None:
        self._cancelled = True
        self._pool.cancel()

    def close(self) -> None:
        self._pool.close(self.STOP_TIMEOUT_S, now=self._cancelled)
        shutil.rmtree(self._root, ignore_errors=True)


def _died(task: dict, reason: str) -> dict:
    """The outcome of a case whose worker died."""
    return {"index": task["index"], "status": "failed", "message": reason, "summary": None, "npz": None,
            "worker": None, "wall_time_s": None}


#: The environment of the workers of a LocalCluster started here: one BLAS thread each, and
#: glibc's own memory trimming (Dask's default MALLOC_TRIM_THRESHOLD_ of 64 KiB makes the
#: allocator map and unmap the FE solvers' arrays at every step: benchmarks/blas_threads.py).
LOCAL_WORKER_ENVIRON = {"OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1, "OPENBLAS_NUM_THREADS": 1}


class DaskExecutor(Executor):
    """A Dask cluster: ``scheduler`` its address, or ``local`` worker processes of a
    ``LocalCluster`` started here (one thread each, environment
    :data:`LOCAL_WORKER_ENVIRON`). The FMUs and files are scattered once to every worker;
    the outcomes come back to this process."""

    name = "dask"
    _maps = 0  # a map's number: part of its tasks' keys, so that no map reuses another's results

    def __init__(self, scheduler: str | None = None, local: int | None = None):
        try:
            from distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover - dask is a dependency
            from pcosim_base import InputError
            raise InputError("Dask is not installed: pip install 'dask[distributed]'") from None
        self._cluster = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="20s")
            except OSError as exc:
                from pcosim_base import InputError
                raise InputError(f"--scheduler {scheduler!r}: no Dask scheduler answers there ({exc})") from None
        else:
            import dask

            from .dask_worker import quiet
            quiet()  # the nanny's warnings (a worker killed when it does not stop in time) too
            with dask.config.set({"distributed.nanny.pre-spawn-environ": dict(LOCAL_WORKER_ENVIRON),
                                  "distributed.worker.preload": ["orchestrator.study.dask_worker"],
                                  "distributed.scheduler.allowed-failures": RUNS_PER_CASE - 1}):
                self._cluster = LocalCluster(n_workers=local, threads_per_worker=1, processes=True,
                                             dashboard_address=None)
            self.client = Client(self._cluster)
        self.workers = max(1, len(self.client.scheduler_info()["workers"]))
        self._futures = []

    def map_unordered(self, tasks, blobs, fn=run_task):
        from distributed import KilledWorker, as_completed
        shared = self.client.scatter(blobs, broadcast=True) if blobs else {}
        self._maps += 1
        self._futures = [self.client.submit(fn, t, {d: shared[d] for d in map(_digest_of, t.get("refs", ()))},
                                            pure=False, key=f"pcosim-{fn.__name__}-{self._maps}-{t['index']}-"
                                            f"{digest(repr(t).encode())[:12]}") for t in tasks]
        task_of = {f.key: t for f, t in zip(self._futures, tasks)}
        for f in as_completed(self._futures):
            if f.cancelled():
                continue
            try:
                yield f.result()
            except KilledWorker as exc:  # the workers running it died: the others go on
                yield _died(task_of[f.key], f"the Dask workers running it died ({exc})".splitlines()[0])

    def cancel(self) -> None:
        self.client.cancel(self._futures)

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()
