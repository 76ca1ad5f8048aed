"""The "auto" algorithm: iterative coupling where every FMU can save and restore its state,
else the FMUs that can iterated around a single step of those that cannot (:class:`Auto`).
"""
from __future__ import annotations

from .iterative import Iterative

__all__ = ["Auto"]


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

    def __init__(self, tolerance: float, max_iterations: int, relaxation: float, order: list[int],
                 acceleration: str = "auto"):
        super().__init__(tolerance, max_iterations, relaxation, order, acceleration)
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
        q = h / self._prev_h if prev is not None else 0.0
        U = [a + q * (a - b) for a, b in zip(u0, prev)] if prev is not None else list(u0)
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
        self._prev, self._prev_h = u0, h
        return 2
