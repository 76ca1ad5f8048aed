"""A run's figures, drawn beside it.

matplotlib's import and the drawing of a figure cost a run more than its other outputs
together. :class:`FigureJobs` starts one helper process per figure when the run starts (a
fork of this process, where the system has fork and this process has one thread): it
imports matplotlib while the run sets up and steps, then waits for its figure's data, draws
it and says so. The figures are then drawn side by side while the run writes its other
files. Where no helper can be started, each figure is drawn here when it is handed over.

The helpers run at the run's own priority: at a lower one they would get no core while
other work keeps the machine busy (a second run, a test suite), and the run, which waits for
its figures, would wait for that work to end; at the same priority the run's whole time is
the same on an idle machine (its stepping shares the cores with the helpers' import).

Helpers ignore Ctrl-C and SIGHUP (the run itself decides what a signal ends); a run that
ends early stops them.
"""
from __future__ import annotations

import os
import signal
import traceback
from pathlib import Path
from typing import Callable

from . import forking

__all__ = ["FigureJobs"]


def _helper(conn, others, parent: int) -> None:
    """A helper's life: matplotlib imported, then one figure drawn (or none); it ends when
    the run's process does (``parent``). ``others``: the run's ends of the pipes, this one's
    and those of helpers started before it, closed here, so that a pipe is closed when the
    run's end of it is."""
    for c in others:
        c.close()
    for name in ("SIGINT", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_IGN)
    from .plots import pyplot, warm_up
    pyplot()
    warm_up()
    try:
        while not conn.poll(0.5):
            if os.getppid() != parent:  # the run's process ended without a word
                return
        job = conn.recv()
    except EOFError:
        return
    if job is None:
        return
    fn, path, args = job
    try:
        fn(path, *args)
        conn.send(None)
    except OSError as exc:
        conn.send(("os", exc.errno, exc.strerror or str(exc)))
    except BaseException:  # noqa: BLE001 - a bug: its traceback goes to the run
        conn.send(("error", traceback.format_exc()))
    finally:
        conn.close()


class FigureJobs:
    """``jobs = FigureJobs(["a.png", "b.png"])`` at the start of a run; ``jobs.draw("a.png",
    fn, path, *args)`` hands figure a over (``fn(path, *args)`` draws it; a module-level
    function); ``jobs.wait()`` returns when every figure handed over is written, raising an
    OSError whose ``filename`` is the figure's name if one could not be; ``jobs.close()``
    stops the helpers."""

    def __init__(self, names: list[str]):
        self._helpers: dict[str, tuple] = {}
        self._pending: list[str] = []
        if not names or not forking.can_fork():
            return
        ctx = forking.fork_context()
        ours = []
        for name in names:
            mine, theirs = ctx.Pipe()
            ours.append(mine)
            p = ctx.Process(target=_helper, args=(theirs, list(ours), os.getpid()), name=f"pcosim-figure-{name}",
                            daemon=True)
            p.start()
            theirs.close()
            self._helpers[name] = (p, mine)

    @property
    def beside(self) -> bool:
        """Whether the figures are drawn by helpers (else here)."""
        return bool(self._helpers)

    def draw(self, name: str, fn: Callable, path: Path, *args) -> None:
        helper = self._helpers.get(name)
        if helper is None:
            fn(path, *args)
            return
        helper[1].send((fn, path, args))
        self._pending.append(name)

    def wait(self) -> None:
        pending, self._pending = self._pending, []
        for name in pending:
            p, conn = self._helpers.pop(name)
            try:
                reply = conn.recv()
            except EOFError:
                reply = ("error", f"its helper process ended with status {p.exitcode} before drawing it")
            conn.close()
            p.join()
            if reply is None:
                continue
            if reply[0] == "os":
                raise OSError(reply[1], reply[2], name)
            raise RuntimeError(f"the figure {name} could not be drawn:\n{reply[1]}")

    def close(self) -> None:
        """Stop the helpers: those without a figure are told there is none."""
        for name, (p, conn) in list(self._helpers.items()):
            try:
                if name not in self._pending:
                    conn.send(None)
            except OSError:
                pass
            conn.close()
            p.join(2.0)
            if p.is_alive():
                p.kill()
                p.join()
        self._helpers.clear()
        self._pending = []
