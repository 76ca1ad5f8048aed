"""The co-simulation master: execution (instances and plumbing), algorithms, recorder.

Roles as in libcosim: an :class:`Execution` owns the FMU instances and the connections and
keeps time as integer ticks (1 tick = 1 ns, never ``t += dt``); an algorithm
(:class:`Jacobi`, :class:`GaussSeidel`, :class:`Iterative`) advances it by one communication
step; a :class:`Recorder` observes (read-only) after every step.
"""
from __future__ import annotations

import signal
import threading
import time as _time
from dataclasses import dataclass, field

import numpy as np

from .fmi import FmuError, FmuInstance
from .system import Scenario, ScenarioError

__all__ = ["TICKS_PER_SECOND", "Execution", "Jacobi", "GaussSeidel", "Iterative", "make_algorithm",
           "Recorder", "RunOutcome"]

TICKS_PER_SECOND = 1_000_000_000


def to_ticks(seconds: float, what: str) -> int:
    ticks = round(seconds * TICKS_PER_SECOND)
    if ticks <= 0 or abs(ticks / TICKS_PER_SECOND - seconds) > 1e-12 * max(1.0, seconds):
        raise ScenarioError(f"{what} must be a positive whole number of nanoseconds (got {seconds!r} s)")
    return ticks


class _Node:
    """One instance in the execution: its FMU, its coupled inputs and the outputs others read."""

    def __init__(self, inst: FmuInstance, in_names, out_names, n_coupled: int | None = None):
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
        self.sources: list[tuple[int, int]] = []  # for each input: (node index, output index)
        self.out = [0.0] * len(self.out_names)
        self.hold_midpoint = False  # iterative coupling of an FMU that cannot ramp its inputs

    def gather(self, nodes) -> list[float]:
        return [nodes[j].out[k] for j, k in self.sources]


class Execution:
    """Instances of a validated scenario, connected, in initialisation then stepping."""

    def __init__(self, scenario: Scenario, paths: dict, algorithm: str | None = None,
                 observed: list[str] = ()) -> None:
        self.scenario = scenario
        self.algorithm_name = algorithm or scenario.run.algorithm
        self.instances: dict[str, FmuInstance] = {}
        try:
            for spec in scenario.instances:
                self.instances[spec.name] = FmuInstance(spec.name, paths[spec.name])
        except Exception:
            self.close()
            raise
        targets: dict[str, list] = {n: [] for n in self.instances}
        needed: dict[str, list] = {n: [] for n in self.instances}
        for c in scenario.connections:
            (si, sv), (ti, tv) = c.split()
            targets[ti].append((tv, si, sv))
            if sv not in needed[si]:
                needed[si].append(sv)
        n_coupled = {n: len(v) for n, v in needed.items()}
        for ref in observed:  # read with the coupled outputs, in the same call
            inst, var = ref.split(".", 1)
            if inst not in self.instances:
                self.close()
                raise ScenarioError(f"recorded variable '{ref}': no instance '{inst}'")
            self.instances[inst].var(var)
            if var not in needed[inst]:
                needed[inst].append(var)
        self.names = [i.name for i in scenario.instances]
        self.nodes = [_Node(self.instances[n], [t[0] for t in targets[n]], needed[n], n_coupled[n])
                      for n in self.names]
        index = {n: i for i, n in enumerate(self.names)}
        for node, n in zip(self.nodes, self.names):
            node.sources = [(index[si], self.nodes[index[si]].out_names.index(sv)) for _, si, sv in targets[n]]
        self.tick = 0
        self.step_ticks = to_ticks(scenario.run.step, "[run] step")

    @property
    def time(self) -> float:
        return self.tick / TICKS_PER_SECOND

    # -- initialisation ----------------------------------------------------------------------
    def initialize(self) -> None:
        """Set parameters, then leave initialisation instance by instance in scenario order,
        handing each one's outputs to the inputs of those that follow (so a pantograph starts
        in contact with the wire height the catenary gives it)."""
        for spec in self.scenario.instances:
            inst = self.instances[spec.name]
            inst.enter_initialization(0.0)
            params = dict(spec.parameters)
            if self.algorithm_name == "iterative" and "input_interpolation" in inst.variables:
                params.setdefault("input_interpolation", 2)  # third order for strong coupling
            try:
                inst.set_parameters(params)
            except ValueError as exc:
                raise ScenarioError(str(exc)) from None
        if self.algorithm_name == "iterative":
            for node, spec in zip(self.nodes, self.scenario.instances):
                ramps = ("input_interpolation" in node.inst.variables
                         and spec.parameters.get("input_interpolation", 2) != 0)
                node.hold_midpoint = bool(node.in_names) and not ramps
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

    def close(self) -> None:
        for inst in self.instances.values():
            inst.close()


class Jacobi:
    """All instances step in parallel from the outputs at the start of the step."""

    name = "jacobi"

    def step(self, exe: Execution) -> int:
        t, h = exe.time, exe.step_ticks / TICKS_PER_SECOND
        nodes = exe.nodes
        inputs = [n.gather(nodes) for n in nodes]
        for node, u in zip(nodes, inputs):
            if node.in_names:
                node.set_in(u)
        for node in nodes:
            node.inst.do_step(t, h)
        for node in nodes:
            node.out = node.get_out()
        exe.tick += exe.step_ticks
        return 1


class GaussSeidel:
    """Instances step one after the other, each with the newest outputs of the others."""

    name = "gauss-seidel"

    def __init__(self, order: list[int]):
        self.order = order

    def step(self, exe: Execution) -> int:
        t, h = exe.time, exe.step_ticks / TICKS_PER_SECOND
        nodes = exe.nodes
        for i in self.order:
            node = nodes[i]
            if node.in_names:
                node.set_in(node.gather(nodes))
            node.inst.do_step(t, h)
            node.out = node.get_out()
        exe.tick += exe.step_ticks
        return 1


#: relative change of a torn input that counts as converged whatever its change over the
#: step: some thousand ulps, the rounding level of an FE model's solve
ROUNDING_FLOOR = 1e-12


class Iterative:
    """Strong coupling: repeat each step from saved states until the coupling is consistent.

    Each iteration is a Gauss-Seidel sweep in the scenario's order; the inputs of an instance
    whose source steps after it (the torn inputs) are estimates of their end-of-step values:
    linearly extrapolated at the first iteration, then updated with Aitken's dynamic
    relaxation (starting from ``relaxation``, then from the factor the previous step ended
    with). FMUs with an ``input_interpolation`` parameter follow the parabola through the end
    value and the two before it (2, unless the scenario sets it); others get the mean of the
    start and end values.
    Converged when every torn input changes by less than ``tolerance`` times its change over
    the step, or by less than ROUNDING_FLOOR of its value (where the input barely changes
    over the step, e.g. at a turning point of the force, the first test would ask for less
    than the FMUs' rounding), or after ``max_iterations`` (counted in the summary).
    """

    name = "iterative"

    def __init__(self, tolerance: float, max_iterations: int, relaxation: float, order: list[int]):
        self.tol, self.max_it, self.omega, self.order = tolerance, max_iterations, relaxation, order
        self.unconverged_steps = 0
        self.max_residual = 0.0
        self._prev = None  # torn inputs at the start of the previous step

    def _torn(self, exe):
        pos = {i: p for p, i in enumerate(self.order)}
        torn = []
        for i in self.order:
            node = exe.nodes[i]
            for slot, (j, _) in enumerate(node.sources):
                if pos[j] >= pos[i]:
                    torn.append((i, slot))
        return torn

    def _prepare(self, exe):
        torn = self._torn(exe)
        self._torn_slots = torn
        self._torn_src = [exe.nodes[i].sources[s] for i, s in torn]
        # per node in sweep order: (node, [(slot, torn index or None, source node, source output)])
        plan = []
        for i in self.order:
            node = exe.nodes[i]
            slots = []
            for slot, (j, k) in enumerate(node.sources):
                slots.append((torn.index((i, slot)) if (i, slot) in torn else None, j, k))
            plan.append((node, slots))
        self._plan = plan

    def step(self, exe: Execution) -> int:
        t, h = exe.time, exe.step_ticks / TICKS_PER_SECOND
        nodes = exe.nodes
        if not hasattr(self, "_plan"):
            self._prepare(exe)
        plan, torn = self._plan, self._torn_slots
        states = [n.inst.get_state() for n in nodes]
        start_in = [n.gather(nodes) for n in nodes]
        u0 = [start_in[i][s] for i, s in torn]
        prev = self._prev
        U = [2.0 * a - b for a, b in zip(u0, prev)] if prev is not None else list(u0)
        omega = self.omega
        r_old = None
        it = 0
        try:
            while True:
                it += 1
                if it > 1:
                    for node, st in zip(nodes, states):
                        node.inst.set_state(st)
                for node, slots in plan:
                    if slots:
                        u = [U[ti] if ti is not None else nodes[j].out[k] for ti, j, k in slots]
                        if node.hold_midpoint:
                            u = [0.5 * (a + b) for a, b in zip(u, start_in[nodes.index(node)])]
                        node.set_in(u)
                    node.inst.do_step(t, h)
                    node.out = node.get_coupled()  # the recorded-only outputs once converged
                if not torn:
                    break
                new = [nodes[j].out[k] for j, k in self._torn_src]
                r = [a - b for a, b in zip(new, U)]
                res = 0.0
                for ri, a, b in zip(r, new, u0):
                    q = abs(ri) / max(abs(a - b), ROUNDING_FLOOR / self.tol * abs(a) + 1e-300)
                    if q > res:
                        res = q
                if res <= self.tol or it >= self.max_it:
                    if res > self.tol:
                        self.unconverged_steps += 1
                        self.max_residual = max(self.max_residual, res)
                    break
                if r_old is not None:  # Aitken's dynamic relaxation
                    dr = [a - b for a, b in zip(r, r_old)]
                    den = sum(d * d for d in dr)
                    if den > 0:
                        omega = -omega * sum(a * d for a, d in zip(r_old, dr)) / den
                U = [a + omega * b for a, b in zip(U, r)]
                r_old = r
        finally:
            for node, st in zip(nodes, states):
                node.inst.free_state(st)
        for node in nodes:
            if node.n_coupled < len(node.out_names):
                node.out = node.get_out()
        # the relaxation that converged is the best first guess for the next step
        if 0.0 < omega < 2.0:
            self.omega = omega
        self._prev = u0
        exe.tick += exe.step_ticks
        return it


def make_algorithm(scenario: Scenario, names: list[str], algorithm: str | None = None):
    run = scenario.run
    name = algorithm or run.algorithm
    if name == "jacobi":
        return Jacobi()
    if name == "gauss-seidel":
        order = [names.index(n) for n in run.order] if run.order else list(range(len(names)))
        return GaussSeidel(order)
    if name == "iterative":
        order = [names.index(n) for n in run.order] if run.order else list(range(len(names)))
        return Iterative(run.tolerance, run.max_iterations, run.relaxation, order)
    raise ScenarioError(f"unknown algorithm '{name}'")


@dataclass
class RunOutcome:
    status: str = "completed"  # completed | interrupted | failed
    message: str = ""
    failed_instance: str = ""
    failed_time: float | None = None
    steps: int = 0
    wall_time: float = 0.0
    iterations: list = field(default_factory=list)


class Recorder:
    """Records chosen variables (as 'instance.variable') every ``every`` steps, in memory.

    The variables must have been given to the :class:`Execution` as ``observed``: they are
    read with the coupled outputs after every step, so recording costs no FMI call."""

    def __init__(self, exe: Execution, variables: list[str], n_steps: int, every: int = 1):
        self.variables = list(dict.fromkeys(variables))
        self.every = every
        index = {n: i for i, n in enumerate(exe.names)}
        self._refs = []
        for ref in self.variables:
            inst, var = ref.split(".", 1)
            node = exe.nodes[index[inst]]
            self._refs.append((node, node.out_names.index(var)))
        n_rec = n_steps // every + 1
        self.t = np.full(n_rec, np.nan)
        self.data = np.full((n_rec, len(self.variables)), np.nan)
        self.n = 0

    def observe(self, exe: Execution, step_index: int) -> None:
        if step_index % self.every:
            return
        self.data[self.n] = [node.out[k] for node, k in self._refs]
        self.t[self.n] = exe.time
        self.n += 1

    def column(self, ref: str) -> np.ndarray:
        return self.data[: self.n, self.variables.index(ref)]

    @property
    def times(self) -> np.ndarray:
        return self.t[: self.n]


def simulate(exe: Execution, algorithm, recorder: Recorder, n_steps: int, progress=None) -> RunOutcome:
    """Run ``n_steps`` communication steps; stops cleanly on Ctrl-C or an FMU failure,
    keeping what was recorded.

    Ctrl-C only sets a flag that is checked between steps: a KeyboardInterrupt raised inside
    an FMU's own Python code (pythonfmu runs in this interpreter) would break the FMU."""
    out = RunOutcome()
    recorder.observe(exe, 0)
    t0 = _time.perf_counter()
    iters = np.zeros(n_steps, dtype=np.int32)
    stop = []
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGINT, lambda *_: stop.append(True))
    try:
        for k in range(1, n_steps + 1):
            if stop:
                raise KeyboardInterrupt
            iters[k - 1] = algorithm.step(exe)
            recorder.observe(exe, k)
            out.steps = k
            if progress is not None and k % 256 == 0:
                progress(k)
    except KeyboardInterrupt:
        out.status, out.message = "interrupted", f"interrupted by the user at t = {exe.time:.6g} s"
    except FmuError as exc:
        out.status, out.message = "failed", str(exc)
        out.failed_instance, out.failed_time = exc.instance, exc.time
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    out.wall_time = _time.perf_counter() - t0
    out.iterations = iters[: out.steps]
    if progress is not None:
        progress(out.steps)
    return out
