"""Coupling algorithms of the co-simulation master: Jacobi, Gauss-Seidel and iterative
(strong) coupling. An algorithm advances an :class:`~orchestrator.execution.Execution` by
one communication step; it knows the execution's nodes (their FMU instances, inputs and
the outputs they read), not the scenario file.
"""
from __future__ import annotations

from pantograph_model.base import InputError

__all__ = ["Algorithm", "Jacobi", "GaussSeidel", "Iterative", "Auto", "ALGORITHMS", "make_algorithm",
           "ROUNDING_FLOOR", "INPUT_INTERPOLATION"]

#: The FMU parameter of pcosim's FMUs that selects how an input is reconstructed over a
#: step (0 held, 1 ramped from the previous value, 2 the parabola through the last three).
INPUT_INTERPOLATION = "input_interpolation"


class Algorithm:
    """A coupling algorithm: advances an execution by one communication step.

    Before the FMUs leave initialisation the execution asks :meth:`parameter_defaults` for
    parameter values the algorithm wants of each instance (the scenario's values win), and
    calls :meth:`prepare` once after initialisation; :meth:`step` advances the FMUs from
    ``exe.time`` by ``exe.step_size`` and returns the number of sweeps it took (the execution
    then moves its time on).
    """

    name = ""

    def check(self, fmus: dict) -> None:
        """Refuse, before anything is instantiated, FMUs this algorithm cannot drive
        (``fmus``: instance name -> its model description)."""

    def describe(self) -> str:
        """How the algorithm couples this system, for the run's summary."""
        return self.name

    def parameter_defaults(self, variables: dict) -> dict:
        """Parameters to set on an instance with these FMU variables, unless the scenario does."""
        return {}

    def prepare(self, exe) -> None:
        """Set up for ``exe`` (initialised, not yet stepped)."""

    def step(self, exe) -> int:
        raise NotImplementedError


class Jacobi(Algorithm):
    """All instances step in parallel from the outputs at the start of the step."""

    name = "jacobi"

    def step(self, exe) -> int:
        t, h = exe.time, exe.step_size
        nodes = exe.nodes
        inputs = [n.gather(nodes) for n in nodes]
        for node, u in zip(nodes, inputs):
            if node.in_names:
                node.set_in(u)
        for node in nodes:
            node.inst.do_step(t, h)
        for node in nodes:
            node.out = node.get_out()
        return 1


class GaussSeidel(Algorithm):
    """Instances step one after the other, each with the newest outputs of the others."""

    name = "gauss-seidel"

    def __init__(self, order: list[int]):
        self.order = order

    def step(self, exe) -> int:
        t, h = exe.time, exe.step_size
        nodes = exe.nodes
        for i in self.order:
            node = nodes[i]
            if node.in_names:
                node.set_in(node.gather(nodes))
            node.inst.do_step(t, h)
            node.out = node.get_out()
        return 1


#: relative change of a torn input that counts as converged whatever its change over the
#: step: some thousand ulps, the rounding level of an FE model's solve
ROUNDING_FLOOR = 1e-12


class Iterative(Algorithm):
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

    def check(self, fmus: dict) -> None:
        """Iterative coupling repeats steps: every FMU must save and restore its state."""
        fixed = [n for n, md in fmus.items() if not md.coSimulation.canGetAndSetFMUstate]
        if fixed:
            raise InputError(
                f"instance '{fixed[0]}': its FMU cannot save and restore its state (canGetAndSetFMUstate = "
                f"false), which iterative coupling needs to repeat a step; use algorithm 'auto' (the others "
                f"iterated around one step of '{fixed[0]}') or 'gauss-seidel' or 'jacobi' (no repeats); all "
                f"three are then first order: on the shipped ASM2 scenarios about 0.2-0.5 ms for 1 %, where "
                f"iterative coupling needs 4 ms")

    def describe(self) -> str:
        return (f"iterative: Gauss-Seidel sweeps from saved states until the torn inputs change by less "
                f"than {self.tol:g} of their change over the step (at most {self.max_it})")

    def parameter_defaults(self, variables: dict) -> dict:
        """Third-order input reconstruction for strong coupling, where the FMU offers it."""
        return {INPUT_INTERPOLATION: 2} if INPUT_INTERPOLATION in variables else {}

    def prepare(self, exe) -> None:
        """The sweep plan, and which instances get the mean of the start and end values of
        their inputs (those with inputs that cannot ramp them)."""
        for node in exe.nodes:
            node.hold_midpoint = bool(node.in_names) and node.parameters.get(INPUT_INTERPOLATION, 0) == 0
        self._prepare(exe)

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
            plan.append((node, slots, i))
        self._plan = plan

    @staticmethod
    def _sweep(plan, U, nodes, start_in, t: float, h: float) -> None:
        """Step the nodes of ``plan`` in order: torn inputs from ``U``, the others the newest
        outputs. An instance that holds its inputs steps with the mean of their start and end
        values, then gets the end values, so that outputs that follow its inputs at once
        (direct feedthrough) are those of the end of the step."""
        for node, slots, index in plan:
            if slots:
                u = [U[ti] if ti is not None else nodes[j].out[k] for ti, j, k in slots]
                if node.hold_midpoint:
                    node.set_in([0.5 * (a + b) for a, b in zip(u, start_in[index])])
                    node.inst.do_step(t, h)
                    node.set_in(u)
                    node.out = node.get_coupled()
                    continue
                node.set_in(u)
            node.inst.do_step(t, h)
            node.out = node.get_coupled()  # the recorded-only outputs once converged

    @staticmethod
    def _read_recorded(nodes) -> None:
        """The outputs read only for the record, once the step is final."""
        for node in nodes:
            if node.n_coupled < len(node.out_names):
                node.out = node.get_out()

    def step(self, exe) -> int:
        t, h = exe.time, exe.step_size
        nodes = exe.nodes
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
                self._sweep(plan, U, nodes, start_in, t, h)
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
        self._read_recorded(nodes)
        # the relaxation that converged is the best first guess for the next step
        if 0.0 < omega < 2.0:
            self.omega = omega
        self._prev = u0
        return it


class Auto(Iterative):
    """Iterative coupling where every FMU can save and restore its state; otherwise the FMUs
    that can (R) are iterated around a single step of those that cannot (N).

    With N present, each step is: a predicting sweep of R (the inputs N gives them linearly
    extrapolated), one step of N with R's predicted outputs (their mean over the step where N
    holds its inputs), then R restored and stepped again with N's actual outputs. R ends the
    step consistent with what N did; N's inputs carry the extrapolation's error, second order
    in the step.
    """

    name = "auto"

    def __init__(self, tolerance: float, max_iterations: int, relaxation: float, order: list[int]):
        super().__init__(tolerance, max_iterations, relaxation, order)
        self._fixed: list[str] = []
        self._names: list[str] = []

    def check(self, fmus: dict) -> None:
        self._names = list(fmus)
        self._fixed = [n for n, md in fmus.items() if not md.coSimulation.canGetAndSetFMUstate]

    def describe(self) -> str:
        if not self._fixed:
            return "auto: " + super().describe()
        rolled = [n for n in self._names if n not in self._fixed]
        return (f"auto: {', '.join(self._fixed)} cannot save and restore its state (canGetAndSetFMUstate = "
                f"false): stepped once per step between a predicting and a correcting sweep of "
                f"{', '.join(rolled) or 'no other instance'}")

    def prepare(self, exe) -> None:
        fixed = {i for i, n in enumerate(exe.names) if n in self._fixed}
        self.order = [i for i in self.order if i not in fixed] + [i for i in self.order if i in fixed]
        super().prepare(exe)
        self._rolled = [p for p in self._plan if p[2] not in fixed]
        self._once = [p for p in self._plan if p[2] in fixed]

    def step(self, exe) -> int:
        if not self._fixed:
            return super().step(exe)
        t, h = exe.time, exe.step_size
        nodes = exe.nodes
        rolled = [nodes[p[2]] for p in self._rolled]
        states = [n.inst.get_state() for n in rolled]
        start_in = [n.gather(nodes) for n in nodes]
        u0 = [start_in[i][s] for i, s in self._torn_slots]
        prev = self._prev
        U = [2.0 * a - b for a, b in zip(u0, prev)] if prev is not None else list(u0)
        try:
            self._sweep(self._rolled, U, nodes, start_in, t, h)  # predict
            self._sweep(self._once, U, nodes, start_in, t, h)
            for node, st in zip(rolled, states):
                node.inst.set_state(st)
            actual = [nodes[j].out[k] for j, k in self._torn_src]
            self._sweep(self._rolled, actual, nodes, start_in, t, h)  # correct
        finally:
            for node, st in zip(rolled, states):
                node.inst.free_state(st)
        self._read_recorded(nodes)
        self._prev = u0
        return 2


#: The algorithms by name (the scenario's ``[run] algorithm``), in the order documented.
ALGORITHMS = tuple(c.name for c in (Jacobi, GaussSeidel, Iterative, Auto))


def make_algorithm(run, names: list[str]) -> Algorithm:
    """The algorithm of a scenario's run settings ``run`` (validated), for instances ``names``."""
    order = [names.index(n) for n in run.order] if run.order else list(range(len(names)))
    if run.algorithm == Jacobi.name:
        return Jacobi()
    if run.algorithm == GaussSeidel.name:
        return GaussSeidel(order)
    if run.algorithm == Auto.name:
        return Auto(run.tolerance, run.max_iterations, run.relaxation, order)
    return Iterative(run.tolerance, run.max_iterations, run.relaxation, order)
