"""The co-simulation master's execution: the FMU instances, their connections and time.

Roles as in libcosim: an :class:`Execution` owns the FMU instances and the connections and
keeps time as integer ticks (1 tick = 1 ns, never ``t += dt``); an algorithm
(:mod:`.algorithms`) advances it by one communication step; observers
(:mod:`.observers`: the recorder, the progress bar) look at it, read-only, after every
step. :func:`simulate` runs that loop.
"""
from __future__ import annotations

import signal
import threading
import time as _time
from dataclasses import dataclass, field


from .fmi import FmuError, FmuInstance, FmuRefusedError
from .scenario import Scenario, ScenarioError

__all__ = ["TICKS_PER_SECOND", "to_ticks", "Execution", "RunOutcome", "Interrupts", "simulate"]

TICKS_PER_SECOND = 1_000_000_000


def to_ticks(seconds: float, what: str) -> int:
    """``seconds`` as a whole number of ticks (``what`` names it in the error)."""
    ticks = round(seconds * TICKS_PER_SECOND)
    if ticks <= 0 or abs(ticks / TICKS_PER_SECOND - seconds) > 1e-12 * max(1.0, seconds):
        raise ScenarioError(f"{what} must be a positive whole number of nanoseconds (got {seconds!r} s)")
    return ticks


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


def simulate(exe: Execution, algorithm, observers, n_steps: int, interrupts: Interrupts | None = None) -> RunOutcome:
    """Run ``n_steps`` communication steps, showing the execution to every observer after
    initialisation and after each step; stops cleanly on Ctrl-C (``interrupts``, else its
    own) or an FMU failure, keeping what was observed. The observers are closed at the end."""
    if interrupts is None:
        with Interrupts() as own:
            return simulate(exe, algorithm, observers, n_steps, own)
    out = RunOutcome()
    for obs in observers:
        obs.observe(exe, 0)
    t0 = _time.perf_counter()
    sweeps: dict[int, int] = {}  # a histogram: the memory of a run does not grow with its length
    try:
        for k in range(1, n_steps + 1):
            if interrupts.requested:
                raise KeyboardInterrupt
            it = algorithm.step(exe)
            sweeps[it] = sweeps.get(it, 0) + 1
            exe.tick += exe.step_ticks
            for obs in observers:
                obs.observe(exe, k)
            out.steps = k
    except KeyboardInterrupt:
        out.status, out.signal = "interrupted", interrupts.signal or signal.SIGINT
        who = "the user" if out.signal == signal.SIGINT else interrupts.name
        out.message = f"interrupted by {who} at t = {exe.time:.6g} s"
    except FmuError as exc:
        out.status, out.message = "failed", str(exc)
        out.failed_instance, out.failed_time = exc.instance, exc.time
    finally:
        for obs in observers:
            obs.close(exe, out.steps)
    out.wall_time = _time.perf_counter() - t0
    out.sweeps = dict(sorted(sweeps.items()))
    return out
