"""Adaptive step: iterative coupling whose communication step follows the coupling's error
estimate, with steps rolled back and retried shorter (:class:`Adaptive`).
"""
from __future__ import annotations

import math

from pcosim_base import InputError

from ..ticks import TICKS_PER_SECOND
from .iterative import Iterative

__all__ = ["Adaptive"]


class Adaptive(Iterative):
    """Iterative coupling with a communication step that follows the coupling's error.

    The estimate is the difference between predicted and converged interface values: each
    coupled output, extrapolated to the step's end by the parabola through its last three
    accepted values (t_n-2, t_n-1, t_n), is compared with its converged value. The
    difference is the output's third derivative times (t - t_n-2)(t - t_n-1)(t - t_n) / 6
    at t = t_n+1, which gives that derivative; the parabola the FMUs follow over the step
    (through t_n-1, t_n, t_n+1) then misses the output by at most the third derivative
    times max |(s - t_n-1)(s - t_n)(s - t_n+1)| / 6 over the step: the defect of the input
    an FMU was given, taken relative to the range the output has covered so far (at least
    ERROR_FLOOR of its size). A step whose defect exceeds ``error_tolerance`` is rolled
    back (the FMUs' saved states restored) and retried shorter; the next step is
    h (tol / err)^(1/3) (with a safety factor, at most GROWTH h, at least h / 5; err the
    larger of this step's and the last one's scaled to h, since the third derivative the
    estimate rests on passes through zero now and then), taken down to the ladder of
    steps step * 2^(k / LADDER) (the run's last step excepted), within
    [step / MIN_STEP_DIVISOR, ``max_step``]. Every FMU must take steps of any size
    (canHandleVariableCommunicationStepSize = true) and save and restore its state.
    """

    name = "adaptive"
    SAFETY = 0.85
    GROWTH = 1.25
    #: steps per octave of the ladder of step sizes
    LADDER = 4
    #: the smallest step is the scenario's over this
    MIN_STEP_DIVISOR = 1024
    #: a coupled output's defect is taken relative to at least this share of its size
    ERROR_FLOOR = 0.1

    def __init__(self, tolerance: float, max_iterations: int, relaxation: float, order: list[int],
                 acceleration: str = "auto", error_tolerance: float = 1e-4, step: float = 1e-3,
                 max_step: float | None = None):
        super().__init__(tolerance, max_iterations, relaxation, order, acceleration)
        self.error_tolerance = error_tolerance
        self.max_step = max_step if max_step else 16 * step
        self.accepted = self.rejected = 0
        self.smallest = self.largest = None  # the accepted steps [s]
        self.largest_error = 0.0

    def check(self, fmus: dict) -> None:
        super().check(fmus)
        fixed = [n for n, md in fmus.items() if not md.coSimulation.canHandleVariableCommunicationStepSize]
        if fixed:
            raise InputError(f"instance '{fixed[0]}': its FMU cannot change its step size "
                             f"(canHandleVariableCommunicationStepSize = false), which algorithm 'adaptive' needs; "
                             f"use 'iterative' with a fixed step")

    def describe(self) -> str:
        return (f"adaptive: iterative steps whose interface defect (converged against extrapolated values) is "
                f"kept under {self.error_tolerance:g} of each coupled output's range, rolled back and retried "
                f"shorter above it; " + super().describe().split(": ", 1)[1])

    def prepare(self, exe) -> None:
        super().prepare(exe)
        self._tps = TICKS_PER_SECOND
        self._base = exe.step_ticks
        self.h_ticks = exe.step_ticks
        self.min_ticks = self._on_ladder(max(1, exe.step_ticks // self.MIN_STEP_DIVISOR))
        self.max_ticks = self._on_ladder(max(self.min_ticks, round(self.max_step * TICKS_PER_SECOND)))
        y = self._coupled(exe.nodes)
        self._hist = [(exe.tick, y)]  # the last three accepted (tick, coupled outputs)
        self._rate = 0.0  # the last accepted step's defect over its length cubed [1/tick^3]
        self._lo, self._hi = list(y), list(y)

    def _on_ladder(self, ticks: float) -> int:
        """The longest step of the ladder step * 2^(k / LADDER) (k whole) not over ``ticks``:
        few step sizes and ratios, so that the FMUs' discretisations of a size (a
        factorisation, a matrix exponential) are made once and reused."""
        k = math.floor(self.LADDER * math.log2(max(ticks, 1) / self._base) + 1e-9)
        return max(1, round(self._base * 2.0 ** (k / self.LADDER)))

    def _saved(self):
        return (self._prev, self._prev_h, self.omega, list(self._reused), self.unconverged_steps, self.max_residual)

    def _restore(self, saved) -> None:
        self._prev, self._prev_h, self.omega, reused, self.unconverged_steps, self.max_residual = saved
        self._reused = list(reused)

    @staticmethod
    def _coupled(nodes) -> list:
        return [x for n in nodes for x in n.out[: n.n_coupled]]

    def _predicted(self, tick: int) -> list | None:
        """The coupled outputs at ``tick`` extrapolated by the parabola through the last
        three accepted values (Lagrange, any spacing); None before there are three."""
        if len(self._hist) < 3:
            return None
        (ta, ya), (tb, yb), (tc, yc) = self._hist
        wa = (tick - tb) * (tick - tc) / ((ta - tb) * (ta - tc))
        wb = (tick - ta) * (tick - tc) / ((tb - ta) * (tb - tc))
        wc = (tick - ta) * (tick - tb) / ((tc - ta) * (tc - tb))
        return [wa * a + wb * b + wc * c for a, b, c in zip(ya, yb, yc)]

    def _defect(self, tick: int, y: list, pred: list) -> float:
        """The largest relative defect of the inputs over the step that ends at ``tick``."""
        (ta, _), (tb, _), (tc, _) = self._hist
        node = (tick - ta) * (tick - tb) * (tick - tc)  # the extrapolation errs by y3 node / 6
        h, rho = tick - tc, (tc - tb) / (tick - tc)
        s = ((1.0 - rho) + ((1.0 - rho) ** 2 + 3.0 * rho) ** 0.5) / 3.0 * h  # where |(s + rho h) s (h - s)| peaks
        share = (s + rho * h) * s * (h - s) / node
        worst = 0.0
        for a, b, lo, hi in zip(y, pred, self._lo, self._hi):
            worst = max(worst, abs(a - b) / max(hi - lo, self.ERROR_FLOOR * abs(a), 1e-300))
        return share * worst

    def step(self, exe) -> int:
        nodes = exe.nodes
        t0 = exe.tick
        states = [n.inst.get_state() for n in nodes]
        outs = [list(n.out) for n in nodes]
        saved = self._saved()
        sweeps = 0
        try:
            while True:
                left = exe.stop_tick - t0
                h = left if left < self.h_ticks + self.min_ticks else self.h_ticks
                exe.step_ticks = h
                sweeps += super().step(exe)
                y = self._coupled(nodes)
                pred = self._predicted(t0 + h)
                err = self._defect(t0 + h, y, pred) if pred is not None else 0.0
                # the defect goes as h^3; the next step from the larger of this step's rate and the
                # last one's, as the third derivative the estimate rests on passes through zero
                rate = max(err, self._rate * h ** 3)
                factor = self.SAFETY * (self.error_tolerance / rate) ** (1.0 / 3.0) if rate > 0 else self.GROWTH
                factor = min(self.GROWTH, max(0.2, factor))
                if err <= self.error_tolerance or h <= self.min_ticks:
                    break
                self.rejected += 1  # roll back: the step again from the saved states, shorter
                for node, st, o in zip(nodes, states, outs):
                    node.inst.set_state(st)
                    node.out = list(o)
                self._restore(saved)
                self.h_ticks = max(self.min_ticks, self._on_ladder(min(h * factor, h - 1)))
        finally:
            for node, st in zip(nodes, states):
                node.inst.free_state(st)
        self.accepted += 1
        self.largest_error = max(self.largest_error, err)
        h_s = h / self._tps
        self.smallest = h_s if self.smallest is None else min(self.smallest, h_s)
        self.largest = h_s if self.largest is None else max(self.largest, h_s)
        for i, v in enumerate(y):
            self._lo[i], self._hi[i] = min(self._lo[i], v), max(self._hi[i], v)
        self._hist = self._hist[-2:] + [(t0 + h, y)]
        self._rate = err / h ** 3
        self.h_ticks = min(self.max_ticks, max(self.min_ticks, self._on_ladder(h * factor)))
        exe.step_ticks = h
        return sweeps
