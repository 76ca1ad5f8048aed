"""The co-simulation master's execution: the FMU instances, their connections and time.

Roles as in libcosim: an :class:`Execution` owns the FMU instances and the connections and
keeps time as integer ticks (:mod:`.ticks`: 1 tick = 1 ns, never ``t += dt``); an algorithm
(:mod:`.algorithms`) advances it by one communication step; observers
(:mod:`.observers`: the recorder, the progress bar) look at it, read-only, after every
step. :func:`simulate` runs that loop.
"""
from __future__ import annotations

import os
import signal
import sys
import threading
import time as _time
from dataclasses import dataclass, field
from typing import Callable

from .fmi import FmuError, FmuInstance, FmuRefusedError
from .scenario import Scenario, ScenarioError
from .ticks import TICKS_PER_SECOND, to_ticks

__all__ = ["Execution", "RunOutcome", "Interrupts", "RunDiverged", "FmuCallTimeout", "Watchdog", "simulate",
           "BLAS_THREADS", "blas_threads"]

#: BLAS threads while FMUs run in this process: their matrices are small or banded, where
#: BLAS threads cost more in waking and waiting than they give (and local study workers
#: would share the cores twice over); benchmarks/blas_threads.py measures it.
BLAS_THREADS = 1


def blas_threads(n: int = BLAS_THREADS):
    """A context in which the BLAS libraries loaded in this process use ``n`` threads."""
    from threadpoolctl import threadpool_limits
    return threadpool_limits(limits=n, user_api="blas")


class _Node:
    """One instance in the execution: its FMU, its coupled inputs and the outputs others read."""

    def __init__(self, inst: FmuInstance, in_names, out_names, n_coupled: int | None = None,
                 affine=None):
        self.inst = inst
        self.in_names, self.out_names = list(in_names), list(out_names)
        self.get_out, _ = inst.real_accessor(self.out_names) if self.out_names else (lambda: [], None)
        # the outputs others read come first; the rest are only recorded
        self.n_coupled = len(self.out_names) if n_coupled is None else n_coupled
        if self.n_coupled < len(self.out_names):
            get_c, _ = (inst.real_accessor(self.out_names[: self.n_coupled]) if self.n_coupled
                        else (lambda: [], None))
            self.get_coupled = lambda: get_c() + self.out[self.n_coupled:]
        else:
            self.get_coupled = self.get_out
        _, self.set_in = inst.real_accessor(self.in_names) if self.in_names else (None, lambda v: None)
        #: d(value set)/d(value the connection carries) of each input (its unit factor)
        self.in_factors = [f for f, _ in affine] if affine else [1.0] * len(self.in_names)
        if affine and any(fo != (1.0, 0.0) for fo in affine):  # units converted, transformations
            raw, fs, offs = self.set_in, [f for f, _ in affine], [o for _, o in affine]
            self.set_in = lambda v: raw([f * x + o for x, f, o in zip(v, fs, offs)])
        self.sources: list[tuple[int, int]] = []  # for each input: (node index, output index)
        self.out = [0.0] * len(self.out_names)
        self.parameters: dict = {}  # the parameters set on the instance
        self.hold_midpoint = False  # iterative coupling of an FMU that cannot ramp its inputs

    def gather(self, nodes) -> list[float]:
        return [nodes[j].out[k] for j, k in self.sources]


class Execution:
    """Instances of a validated scenario, connected, in initialisation then stepping."""

    def __init__(self, scenario: Scenario, paths: dict, observed: list[str] = (), couplings=()) -> None:
        """``couplings``: the scenario's validated couplings (``Scenario.couplings``), whose
        factor and offset the inputs get; none: every connection carries its value as it is."""
        self.scenario = scenario
        self.instances: dict[str, FmuInstance] = {}
        try:
            for spec in scenario.instances:
                self.instances[spec.name] = FmuInstance(spec.name, paths[spec.name])
        except Exception:
            self.close()
            raise
        targets: dict[str, list] = {n: [] for n in self.instances}
        needed: dict[str, list] = {n: [] for n in self.instances}
        affine = {k.target: (k.factor, k.offset) for k in couplings}
        for c in scenario.connections:
            (si, sv), (ti, tv) = c.split()
            targets[ti].append((tv, si, sv, affine.get(c.target, (1.0, 0.0))))
            if sv not in needed[si]:
                needed[si].append(sv)
        n_coupled = {n: len(v) for n, v in needed.items()}
        targets_of = {c.target for c in scenario.connections}
        for ref in observed:  # read with the coupled outputs, in the same call
            if ref in targets_of:  # an input: recorded from what its connection carries
                continue
            inst, var = ref.split(".", 1)
            if inst not in self.instances:
                self.close()
                raise ScenarioError(f"recorded variable '{ref}': no instance '{inst}'")
            self.instances[inst].var(var)
            if var not in needed[inst]:
                needed[inst].append(var)
        self.names = [i.name for i in scenario.instances]
        self.nodes = [_Node(self.instances[n], [t[0] for t in targets[n]], needed[n], n_coupled[n],
                            [t[3] for t in targets[n]]) for n in self.names]
        index = {n: i for i, n in enumerate(self.names)}
        for node, n in zip(self.nodes, self.names):
            node.sources = [(index[si], self.nodes[index[si]].out_names.index(sv)) for _, si, sv, _ in targets[n]]
        #: every connected input 'instance.variable' -> (source node, its output index, factor, offset)
        self.inputs = {f"{n}.{tv}": (*src, *fo) for node, n in zip(self.nodes, self.names)
                       for (tv, _, _, fo), src in zip(targets[n], node.sources)}
        self.tick = 0
        self.step_ticks = to_ticks(scenario.run.step, "[run] step")
        self.stop_tick = 0  # the end of the run, set by simulate

    @property
    def time(self) -> float:
        return self.tick / TICKS_PER_SECOND

    @property
    def step_size(self) -> float:
        """The communication step [s]."""
        return self.step_ticks / TICKS_PER_SECOND

    # -- initialisation ----------------------------------------------------------------------
    def initialize(self, algorithm) -> None:
        """Set parameters (the scenario's, then the ``algorithm``'s defaults), then leave
        initialisation instance by instance in scenario order, handing each one's outputs to
        the inputs of those that follow (so a pantograph starts in contact with the wire
        height the catenary gives it); then let the algorithm prepare. An FMU failing here
        refused its set-up (:class:`FmuRefusedError`)."""
        try:
            for spec, node in zip(self.scenario.instances, self.nodes):
                inst = node.inst
                inst.enter_initialization(0.0)
                params = dict(spec.parameters)
                for key, value in algorithm.parameter_defaults(inst.variables).items():
                    params.setdefault(key, value)
                inst.set_parameters(params)
                node.parameters = params
            for node in self.nodes:
                if node.in_names:
                    node.set_in(node.gather(self.nodes))
                node.inst.exit_initialization()
                node.out = node.get_out()
            for node in self.nodes:
                if node.in_names:
                    node.set_in(node.gather(self.nodes))
            for node in self.nodes:
                node.out = node.get_out()
        except FmuRefusedError:
            raise
        except FmuError as exc:
            raise FmuRefusedError(exc.instance, exc.what, exc.messages, exc.time) from None
        algorithm.prepare(self)

    def close(self) -> None:
        for inst in self.instances.values():
            inst.close()


class RunDiverged(RuntimeError):
    """An observed value became non-finite or went beyond its limit: the run cannot be trusted
    from here on (raised by the :class:`~.observers.Guard`)."""

    def __init__(self, instance: str, variable: str, time: float, message: str):
        self.instance, self.variable, self.time = instance, variable, time
        super().__init__(message)


class FmuCallTimeout(RuntimeError):
    """Raised in the main thread when the FMU calls of a step (or of the set-up) took longer
    than the watchdog's timeout."""


class Watchdog:
    """A timeout on the FMU calls of each communication step and of the set-up.

    The master ``arm``s it before a step's calls and ``disarm``s it after. A thread checks it;
    when the calls have taken longer than ``timeout`` seconds it sends SIGALRM to the main
    thread, whose handler raises :class:`FmuCallTimeout` there: inside an FMU that runs Python
    code in this interpreter (pythonfmu), which then fails its call, or in the master. If the
    calls still have not returned after a second ``timeout`` (native code that cannot be
    interrupted, or an FMU that swallowed the exception), ``on_stuck(message)`` is called from
    the watchdog's thread (to write what was computed) and the process ends with status 1.
    Outside the main thread it only measures (``fired`` is set) and never ends the process."""

    def __init__(self, timeout: float, on_stuck: Callable[[str], None] | None = None, exe=None):
        self.timeout = float(timeout)
        self.on_stuck = on_stuck
        self.exe = exe
        self.fired: str = ""  # what timed out, once it has
        self._since: float | None = None
        self._what = ""
        self._limit = self.timeout
        self._setting = "call_timeout"
        self._wake = threading.Event()
        self._done = False
        self._thread: threading.Thread | None = None
        self._previous = None
        self._main = threading.current_thread() is threading.main_thread()

    def __enter__(self) -> "Watchdog":
        if self._main and hasattr(signal, "SIGALRM"):
            self._previous = signal.signal(signal.SIGALRM, self._alarm)
        self._thread = threading.Thread(target=self._watch, name="pcosim-watchdog", daemon=True)
        self._thread.start()
        return self

    def arm(self, what: str, timeout: float | None = None, setting: str = "call_timeout") -> None:
        """Start the clock of calls ``what`` (e.g. "in the step from t = 1 s"); ``timeout``
        and its ``setting`` name replace the watchdog's own until the next ``arm``."""
        self._what = what
        self._limit = self.timeout if timeout is None else float(timeout)
        self._setting = setting
        self._since = _time.monotonic()

    def disarm(self) -> None:
        self._since = None

    def message(self) -> str:
        busy = [n for n, i in (self.exe.instances.items() if self.exe else ()) if getattr(i, "in_call", "")]
        who = (f"instance '{busy[0]}': its {self.exe.instances[busy[0]].in_call} call" if busy
               else "the FMU calls")
        return f"{who} {self._what} did not return within {self._limit:g} s ([run] {self._setting})"

    def _alarm(self, signum, frame) -> None:
        if self._since is not None:
            raise FmuCallTimeout(self.fired or self.message())

    def _watch(self) -> None:
        stage = 0
        while not self._done:
            since = self._since
            if since is None:
                stage = 0
                self._wake.wait(min(self.timeout / 4, 1.0))
                continue
            late, limit = _time.monotonic() - since, self._limit
            if late < limit * (stage + 1):
                self._wake.wait(min(limit * (stage + 1) - late, limit / 4, 1.0) + 1e-3)
                continue
            if self._since is not since:  # the calls returned meanwhile
                continue
            if stage == 0:
                self.fired = self.message()
                stage = 1
                if self._main and self._previous is not None:
                    signal.pthread_kill(threading.main_thread().ident, signal.SIGALRM)
            elif self._main:
                msg = f"{self.fired} and could not be interrupted: the process ends here"
                try:
                    if self.on_stuck:
                        self.on_stuck(msg)
                finally:
                    print(f"pcosim: error: {msg} (recorded data kept)", file=sys.stderr, flush=True)
                    os._exit(1)
            else:
                return

    def __exit__(self, *exc) -> None:
        self._done = True
        self._since = None
        self._wake.set()
        if self._thread is not None:
            self._thread.join()
        if self._previous is not None:
            signal.signal(signal.SIGALRM, self._previous)


@dataclass
class RunOutcome:
    status: str = "completed"  # completed | interrupted | failed
    signal: int | None = None  # the signal that interrupted the run
    message: str = ""
    failed_instance: str = ""
    failed_time: float | None = None
    steps: int = 0
    wall_time: float = 0.0
    sweeps: dict = field(default_factory=dict)  # sweeps a step took -> how many steps took that many


class Interrupts:
    """Ctrl-C (SIGINT), SIGTERM and SIGHUP as a flag while FMUs run: a KeyboardInterrupt
    raised inside an FMU's own Python code (pythonfmu runs in this interpreter) would break the
    FMU, so the handler only records the request (and which signal) and the master acts on it
    between FMU calls. A context manager; outside the main thread (where signals cannot be
    handled) it does nothing."""

    SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))

    def __init__(self):
        self.requested = False
        self.signal: int | None = None
        self._previous: dict = {}

    def __enter__(self) -> "Interrupts":
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame) -> None:
        self.requested = True
        self.signal = self.signal or signum

    @property
    def name(self) -> str:
        return signal.Signals(self.signal).name if self.signal else "SIGINT"

    def __exit__(self, *exc) -> None:
        for sig, previous in self._previous.items():
            signal.signal(sig, previous)


def simulate(exe: Execution, algorithm, observers, n_steps: int, interrupts: Interrupts | None = None,
             watchdog: Watchdog | None = None) -> RunOutcome:
    """Run ``n_steps`` communication steps of the execution's step (an adaptive algorithm
    takes steps of its own length, up to the same end time: ``exe.stop_tick``), showing the execution to every observer after
    initialisation and after each step; stops cleanly on Ctrl-C (``interrupts``, else its
    own), an FMU failure, a step whose FMU calls exceed the ``watchdog``'s timeout or an
    observer finding the run diverged, keeping what was observed. The observers are closed
    at the end."""
    if interrupts is None:
        with Interrupts() as own:
            return simulate(exe, algorithm, observers, n_steps, own, watchdog)
    out = RunOutcome()
    t0 = _time.perf_counter()
    sweeps: dict[int, int] = {}  # a histogram: the memory of a run does not grow with its length
    arm = watchdog.arm if watchdog else (lambda what: None)
    disarm = watchdog.disarm if watchdog else (lambda: None)
    exe.stop_tick = exe.tick + n_steps * exe.step_ticks
    try:
        for obs in observers:
            obs.observe(exe, 0)
        k = 0
        while exe.tick < exe.stop_tick:
            k += 1
            if interrupts.requested:
                raise KeyboardInterrupt
            arm(f"in the step from t = {exe.time:.6g} s")
            it = algorithm.step(exe)  # an adaptive algorithm sets exe.step_ticks to what it advanced
            disarm()
            sweeps[it] = sweeps.get(it, 0) + 1
            exe.tick += exe.step_ticks
            out.steps = k
            for obs in observers:
                obs.observe(exe, k)
    except KeyboardInterrupt:
        out.status, out.signal = "interrupted", interrupts.signal or signal.SIGINT
        who = "the user" if out.signal == signal.SIGINT else interrupts.name
        out.message = f"interrupted by {who} at t = {exe.time:.6g} s"
    except (FmuError, FmuCallTimeout) as exc:
        disarm()
        out.status = "failed"
        if watchdog and watchdog.fired:
            out.message, out.failed_time = watchdog.fired, exe.time
            out.failed_instance = next((n for n, i in exe.instances.items() if getattr(i, "in_call", "")), "")
        else:
            out.message = str(exc)
            out.failed_instance, out.failed_time = getattr(exc, "instance", ""), getattr(exc, "time", exe.time)
    except RunDiverged as exc:
        out.status, out.message = "failed", str(exc)
        out.failed_instance, out.failed_time = exc.instance, exc.time
    finally:
        for obs in observers:
            obs.close(exe, out.steps)
    out.wall_time = _time.perf_counter() - t0
    out.sweeps = dict(sorted(sweeps.items()))
    return out
