"""The companion runs of the error estimate (:mod:`.accuracy`): the scenario again at 2 and
4 times the communication step.

They start before the main run and run beside it where they can, so that on a machine with
a second core they cost the run's wall time next to nothing:

* in a forked copy of this process (both, one after the other), when every FMU of the run can
  be instantiated again in a process that has already loaded it (:func:`in_process_safe`)
  and this process may fork (a POSIX system, one thread, not a daemonic worker);
* each in a fresh Python process of its own, when an FMU may not survive a second
  instantiation in one process (plain pythonfmu FMUs made elsewhere);
* otherwise in this process, after the main run, one after the other.

The summary says which (:data:`MODES`). Ctrl-C reaches the
forked and the fresh processes as well (they share the terminal's process group) and stops
them; a main run that does not complete stops them too.
"""
from __future__ import annotations

import multiprocessing
import sys
from pathlib import Path
from typing import Callable

from . import forking
from .build import source_digest
from .fmi import model_info
from .ticks import to_ticks

__all__ = ["COMPANION_FACTORS", "MODES", "in_process_safe", "companion_factors", "Companions"]

#: The companion runs of the error estimate, at these multiples of the communication step
COMPANION_FACTORS = (2, 4)

#: How the companion runs can be made, and how the summary says it
MODES = {"forked": "beside the main run, in a forked copy of this process, one after the other",
         "fresh": "beside the main run, each in a fresh process of its own (an FMU of the run may not survive a "
                  "second instantiation in one process)",
         "here": "in this process, after the main run, one after the other"}


def in_process_safe(path: Path) -> bool:
    """Whether an FMU can be instantiated again in a process that has loaded it: one pcosim
    built, or one not made by pythonfmu (whose plain 0.7 wrapper may crash on a second
    instantiation) that does not declare it can be instantiated only once."""
    if source_digest(path) is not None:
        return True
    md = model_info(path)[0]
    return not (md.generationTool or "").lower().startswith("pythonfmu") and \
        not md.coSimulation.canBeInstantiatedOnlyOncePerProcess


def companion_factors(sc) -> list[int]:
    """The factors of :data:`COMPANION_FACTORS` whose step divides the stop time, up to the
    first that does not."""
    step_ticks, stop_ticks = to_ticks(sc.run.step, "[run] step"), to_ticks(sc.run.stop_time, "[run] stop_time")
    out = []
    for k in COMPANION_FACTORS:
        if stop_ticks % (k * step_ticks):
            break
        out.append(k)
    return out


def _run_all(runner, scs: dict, build_dir) -> dict:
    """Each companion in turn (factor -> the runner's result), none after one that fails."""
    done = {}
    for k, sc in scs.items():
        done[k] = runner(sc, build_dir)
        if done[k][0] != "completed":
            break
    return done


def _without_unpacked_fmus(path: list[str]) -> list[str]:
    """``sys.path`` without the folders of unpacked FMUs (a pythonfmu FMU puts its
    ``resources`` there): a fresh process takes the packages from the installation."""
    def unpacked_fmu(entry: str) -> bool:
        p = Path(entry)
        return p.name == "resources" and (p.parent / "modelDescription.xml").is_file()

    return [e for e in path if not e or not unpacked_fmu(e)]


def _forked(runner, scs: dict, build_dir, conn, ours) -> None:
    ours.close()  # the parent's end: the pipe closes when the parent's does
    try:
        conn.send(("done", _run_all(runner, scs, build_dir)))
    except BaseException as exc:  # noqa: BLE001 - whatever happens is reported to the parent
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


class Companions:
    """The companion runs of one scenario: started when made, collected after the main run.

    ``runner(scenario, build_dir)`` makes one run and returns (status, message, signal,
    record); it must be a module-level function (a fresh process imports it by name)."""

    def __init__(self, sc, paths: dict, build_dir, runner: Callable):
        self.factors = companion_factors(sc)
        self.scs = {k: sc.with_run(step=k * sc.run.step, error_estimate=False) for k in self.factors}
        self.step = sc.run.step
        self.build_dir = str(build_dir) if build_dir else None
        self.runner = runner
        self._process = self._pool = self._jobs = self._conn = None
        self.failed_start = ""
        safe = all(in_process_safe(p) for p in paths.values())
        self.mode = ("forked" if forking.can_fork() else "here") if safe else "fresh"
        if not self.factors:
            return
        if self.mode == "forked":
            ctx = forking.fork_context()
            self._conn, child = ctx.Pipe(duplex=False)
            self._process = ctx.Process(target=_forked, args=(runner, self.scs, self.build_dir, child, self._conn),
                                        name="pcosim-companions", daemon=True)
            self._process.start()
            child.close()
        elif self.mode == "fresh":
            from concurrent.futures import ProcessPoolExecutor
            path = list(sys.path)
            sys.path[:] = _without_unpacked_fmus(path)  # what the fresh processes are given
            try:
                self._pool = ProcessPoolExecutor(max_workers=len(self.factors),
                                                 mp_context=multiprocessing.get_context("spawn"))
                self._jobs = {k: self._pool.submit(runner, s, self.build_dir) for k, s in self.scs.items()}
            except Exception as exc:  # e.g. in a daemonic worker process, which may not start processes
                self.cancel()
                self.failed_start = str(exc)
            finally:
                sys.path[:] = path

    def collect(self, interrupts) -> dict:
        """factor -> the companion's record, or the reason there is none (none after the
        first that could not be made); an interrupted companion passes its signal on to the
        main run's ``interrupts``."""
        if self.failed_start:
            k = self.factors[0]
            return {k: f"the run at {k * self.step:g} s could not be made in a process of its own: "
                       f"{self.failed_start}"}
        done: dict = {}
        if self.factors and self.mode == "here":
            done = _run_all(self.runner, self.scs, self.build_dir)
        elif self._process is not None:
            while not self._conn.poll(0.25):  # returns as soon as they are done
                if interrupts.requested:  # a signal the copy did not get (SIGTERM to this process)
                    self.cancel()
                    return {self.factors[0]: f"the run at {self.factors[0] * self.step:g} s interrupted: "
                                             f"stopped with the main run"}
            try:
                kind, value = self._conn.recv()
            except EOFError:  # the copy ended without a word: killed, or a crash in an FMU
                kind, value = "error", f"the process ended with status {self._process.exitcode}"
            self._process.join()
            self._conn.close()
            if kind == "error":
                k = self.factors[0]
                return {k: f"the companion runs failed in their process: {value}"}
            done = value
        elif self._jobs is not None:
            from concurrent.futures import wait
            try:
                while wait(list(self._jobs.values()), timeout=0.25).not_done:
                    if interrupts.requested:
                        return {self.factors[0]: f"the run at {self.factors[0] * self.step:g} s interrupted: "
                                                 f"stopped with the main run"}
                done = {k: f.result() for k, f in self._jobs.items()}
            finally:
                self.cancel()
        out: dict = {}
        for k in self.factors:
            if k not in done:
                break
            status, message, sig, record = done[k]
            if status != "completed":
                out[k] = f"the run at {k * self.step:g} s {status}: {message}"
                if status == "interrupted":
                    interrupts.requested, interrupts.signal = True, sig
                break
            out[k] = record
        if len(out) < len(COMPANION_FACTORS) and not any(isinstance(v, str) for v in out.values()):
            k = COMPANION_FACTORS[len(out)]
            out[k] = f"stop_time is not a whole number of steps of {k * self.step:g} s"
        return out

    def cancel(self, at_once: bool = False) -> None:
        """Stop the companions that still run (the main run did not complete): asked to end
        (SIGTERM, which ends a run between FMU calls), killed after 5 s or ``at_once``."""
        if self._process is not None and self._process.is_alive():
            self._process.terminate()
            self._process.join(0.0 if at_once else 5.0)
            if self._process.is_alive():
                self._process.kill()
                self._process.join()
        if self._conn is not None:
            self._conn.close()
        if self._pool is not None:
            for f in (self._jobs or {}).values():
                f.cancel()
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
