"""Local worker processes that a study outlives: each worker is given one task at a time
through its own pipe, so that the client knows which case every worker holds. A worker that
dies (killed, out of memory, a crash in an FMU) takes only its case: the case runs again once
on a new worker, and is reported failed if that one dies too; the study goes on. Workers end
with their client (Linux: the parent-death signal; elsewhere when their pipe closes).
"""
from __future__ import annotations

import ctypes
import os
import signal
import time
from collections import deque
from multiprocessing.connection import wait

__all__ = ["LocalWorkers", "WorkerDied", "RUNS_PER_CASE"]

#: How many workers a case may take down before it is reported failed (a worker's death may
#: be another program's doing, once; twice is the case's).
RUNS_PER_CASE = 2


class WorkerDied(Exception):
    """The worker running a task ended without an answer."""


def _end_with_parent() -> None:
    """Ask Linux to send this process SIGTERM when its parent ends (no-op elsewhere)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


def _serve(conn, parent: int, init, initargs) -> None:
    """A worker's life: start, say so, then run ``fn(task, {})`` for each message until None."""
    _end_with_parent()
    if os.getppid() != parent:  # the client ended before the signal was asked for
        return
    init(*initargs)
    conn.send(("ready", os.getpid()))
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):  # the client is gone
            return
        if msg is None:
            return
        fn, task = msg
        try:
            conn.send(("done", fn(task, {})))
        except BaseException as exc:  # the caller's to raise
            conn.send(("raised", exc))


class _Worker:
    def __init__(self, ctx, init, initargs):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_serve, args=(child, os.getpid(), init, initargs), daemon=True)
        self.process.start()
        child.close()
        self.pid = None  # set when it says it is ready
        self.task = None  # (task, its runs so far) while it runs one

    def stop(self, timeout: float) -> None:
        """End it: SIGTERM (a running case ends between FMU calls), killed after ``timeout``."""
        if self.process.is_alive():
            self.process.terminate()
        self.process.join(timeout)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self.conn.close()


class LocalWorkers:
    """``jobs`` worker processes of the multiprocessing context ``ctx``, each started with
    ``init(*initargs)``."""

    def __init__(self, jobs: int, ctx, init, initargs=()):
        self._ctx, self._init, self._initargs = ctx, init, initargs
        self._workers = [_Worker(ctx, init, initargs) for _ in range(jobs)]
        self._cancelled = False

    def pids(self) -> list[int]:
        """Wait until every worker has started; their process ids."""
        for w in self._workers:
            while w.pid is None:
                self._hear(w)
        return [w.pid for w in self._workers]

    def _hear(self, w: _Worker):
        """The next message of worker ``w`` (its 'ready' recorded); raises WorkerDied."""
        try:
            kind, value = w.conn.recv()
        except (EOFError, OSError):
            w.process.join()
            raise WorkerDied(_death(w.process.exitcode)) from None
        if kind == "ready":
            w.pid = value
        return kind, value

    def map_unordered(self, fn, tasks, died):
        """Run ``fn(task, {})`` for every task on the workers; yield the outcomes as they
        come. A task whose worker died is given to a new worker until it has had
        RUNS_PER_CASE runs; then ``died(task, reason)`` is yielded in its place."""
        queue = deque((t, 0) for t in tasks)
        self._cancelled = False
        while (queue and not self._cancelled) or any(w.task for w in self._workers):
            for w in self._workers:
                if w.task is None and queue and not self._cancelled:
                    t, runs = queue.popleft()
                    w.task = (t, runs + 1)
                    try:
                        w.conn.send((fn, t))
                    except OSError:  # it has died: its sentinel says so below
                        pass
            busy = [w for w in self._workers if w.task is not None]
            ready = wait([w.conn for w in busy] + [w.process.sentinel for w in self._workers])
            for w in [w for w in self._workers if w.task is None and w.process.sentinel in ready]:
                self._replace(w)  # died idle
            for w in busy:
                if w.conn not in ready and w.process.sentinel not in ready:
                    continue
                (t, runs), reason = w.task, None
                try:
                    while True:
                        kind, value = self._hear(w)
                        if kind != "ready":
                            break
                except WorkerDied as exc:
                    reason = str(exc)
                w.task = None
                if reason is None:
                    if kind == "raised":
                        raise value
                    yield value
                    continue
                self._replace(w)
                if runs < RUNS_PER_CASE:
                    queue.appendleft((t, runs))
                else:
                    yield died(t, f"{reason}, in each of its {runs} runs")

    def _replace(self, w: _Worker) -> None:
        w.stop(0)
        self._workers[self._workers.index(w)] = _Worker(self._ctx, self._init, self._initargs)

    def cancel(self) -> None:
        """Give out no further task (those running finish, unless the workers are closed)."""
        self._cancelled = True

    def close(self, timeout: float, now: bool) -> None:
        """End the workers: told to stop once idle, or, ``now``, terminated (SIGTERM: a
        running case ends between FMU calls; what it still sends is read and dropped, so that
        it is not held up writing), killed after ``timeout``."""
        for w in self._workers:  # told first: a worker whose case SIGTERM ended then reads it
            try:
                w.conn.send(None)
            except OSError:
                pass
            if now and w.process.is_alive():
                w.process.terminate()
        deadline = time.monotonic() + timeout
        alive = [w for w in self._workers if w.process.is_alive()]
        read = {id(w) for w in alive}  # the workers whose pipe may still bring something
        while alive and time.monotonic() < deadline:
            ready = wait([w.conn for w in alive if id(w) in read] + [w.process.sentinel for w in alive],
                         timeout=deadline - time.monotonic())
            for w in alive:
                if id(w) in read and w.conn in ready:
                    try:
                        w.conn.recv()
                    except (EOFError, OSError):
                        read.discard(id(w))
            alive = [w for w in alive if w.process.is_alive()]
        for w in self._workers:
            w.stop(0)


def _death(code) -> str:
    if code is not None and code < 0:
        try:
            return f"its worker process was ended by {signal.Signals(-code).name}"
        except ValueError:
            return f"its worker process was ended by signal {-code}"
    return f"its worker process ended (exit status {code})"
