"""Coupling algorithms of the co-simulation master: Jacobi, Gauss-Seidel and iterative
(strong) coupling. An algorithm advances an :class:`~orchestrator.execution.Execution` by
one communication step; it knows the execution's nodes (their FMU instances, inputs and
the outputs they read), not the scenario file.
"""
from __future__ import annotations

import math

import numpy as np

from pcosim_base import InputError

from .ticks import TICKS_PER_SECOND

__all__ = ["Algorithm", "Jacobi", "GaussSeidel", "Iterative", "Auto", "Adaptive", "ALGORITHMS", "make_algorithm",
           "ROUNDING_FLOOR", "INPUT_INTERPOLATION", "ACCELERATIONS", "REUSE_STEPS"]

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

#: How an iteration of strong coupling updates the torn inputs (the scenario's
#: ``[run] acceleration``): "jacobian" a Newton step with the interface Jacobian composed from
#: the FMUs' step derivatives (outputs named d<output>_d<input>,
#: :func:`~pcosim_base.stepping.step_derivative_name`); "iqn-ils" interface quasi-Newton
#: with least squares over the residuals of this step's and the last REUSE_STEPS steps'
#: iterations; "aitken" Aitken's dynamic relaxation; "auto" the Jacobian where every FMU in
#: the loop gives its step derivatives, else IQN-ILS.
ACCELERATIONS = ("auto", "jacobian", "iqn-ils", "aitken")

#: IQN-ILS: the earlier steps whose iterations' residual differences are reused
REUSE_STEPS = 8

#: IQN-ILS: a residual difference counts as new when at least this fraction of it lies outside
#: the span of the newer ones (the QR filter)
IQN_FILTER = 1e-8


class Iterative(Algorithm):
    """Strong coupling: repeat each step from saved states until the coupling is consistent.

    Each iteration is a Gauss-Seidel sweep in the scenario's order; the inputs of an instance
    whose source steps after it (the torn inputs) are estimates of their end-of-step values:
    linearly extrapolated at the first iteration, then updated by the ``acceleration``
    (:data:`ACCELERATIONS`): with the interface Jacobian, the residual r(U) = H(U) - U of the
    torn inputs U is linear between contact switches and one Newton step makes it vanish;
    IQN-ILS estimates that Jacobian from the residuals of earlier iterations (Degroote et al.
    2009), reused across steps; Aitken relaxes with a factor starting from ``relaxation``,
    then from the one the previous step ended with. FMUs with an ``input_interpolation``
    parameter follow the parabola through the end value and the two before it (2, unless
    the scenario sets it); others get the mean of the start and end values (and no Jacobian).
    Converged when every torn input changes by less than ``tolerance`` times its change over
    the step, or by less than ROUNDING_FLOOR of its value (where the input barely changes
    over the step, e.g. at a turning point of the force, the first test would ask for less
    than the FMUs' rounding), or after ``max_iterations`` (counted in the summary).
    """

    name = "iterative"

    def __init__(self, tolerance: float, max_iterations: int, relaxation: float, order: list[int],
                 acceleration: str = "auto"):
        self.tol, self.max_it, self.omega, self.order = tolerance, max_iterations, relaxation, order
        self.acceleration = acceleration
        self.unconverged_steps = 0
        self.max_residual = 0.0
        self._prev = None  # torn inputs at the start of the previous step
        self._prev_h = 0.0  # and its size [s]
        self._mode = acceleration
        self._why = ""  # why "auto" chose IQN-ILS
        self._reused: list = []  # IQN-ILS: (V, W) residual and output differences of earlier steps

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
        how = {"jacobian": "Newton steps with the interface Jacobian from the FMUs' step derivatives",
               "iqn-ils": f"IQN-ILS (least squares over the residuals of this and the last {REUSE_STEPS} steps)",
               "aitken": "Aitken relaxation"}[self._mode]
        why = f" ({self._why})" if self._why else ""
        return (f"iterative: Gauss-Seidel sweeps from saved states until the torn inputs change by less "
                f"than {self.tol:g} of their change over the step (at most {self.max_it}); {how}{why}")

    def parameter_defaults(self, variables: dict) -> dict:
        """Third-order input reconstruction for strong coupling, where the FMU offers it."""
        return {INPUT_INTERPOLATION: 2} if INPUT_INTERPOLATION in variables else {}

    def prepare(self, exe) -> None:
        """The sweep plan, which instances get the mean of the start and end values of their
        inputs (those with inputs that cannot ramp them) and how the torn inputs are updated."""
        for node in exe.nodes:
            node.hold_midpoint = bool(node.in_names) and node.parameters.get(INPUT_INTERPOLATION, 0) == 0
        self._prepare(exe)
        self._prepare_jacobian(exe)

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

    def _prepare_jacobian(self, exe) -> None:
        """For "jacobian" and "auto": an accessor per instance of the step derivatives of its
        coupled outputs by its inputs (row-major), or why the Jacobian cannot be composed."""
        self._jac = None
        if self.acceleration not in ("jacobian", "auto") or not self._torn_slots:
            self._mode = "aitken" if self.acceleration == "aitken" else (
                "iqn-ils" if self.acceleration == "iqn-ils" else "jacobian")
            return
        from pcosim_base.stepping import step_derivative_name
        missing = ""
        getters = {}
        for node, slots, index in self._plan:
            if not slots or not node.n_coupled:
                continue
            name = exe.names[index]
            if node.hold_midpoint:
                missing = f"instance '{name}' cannot ramp its inputs"
                break
            names = [step_derivative_name(o, i) for o in node.out_names[: node.n_coupled] for i in node.in_names]
            absent = [n for n in names if n not in node.inst.variables]
            if absent:
                missing = f"instance '{name}' has no output '{absent[0]}'"
                break
            getters[index] = node.inst.real_accessor(names)[0]
        if missing:
            if self.acceleration == "jacobian":
                raise InputError(f"[run] acceleration 'jacobian': {missing} (a step derivative); use 'auto' "
                                 f"(IQN-ILS where the Jacobian is not given), 'iqn-ils' or 'aitken'")
            self._mode, self._why = "iqn-ils", missing
            return
        self._mode = "jacobian"
        self._jac = getters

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

    def _interface_jacobian(self) -> list:
        """d(torn sources' outputs)/dU of the sweep just made (rows: torn inputs), by the chain
        rule through the sweep: each instance's step derivatives times the derivatives of its
        inputs (the connections' factors included). Plain lists: the systems are a few
        contact points, where numpy's call overhead would cost more than the arithmetic."""
        n = len(self._torn_slots)
        zero = [0.0] * n
        d_out = {}
        for node, slots, index in self._plan:
            get = self._jac.get(index)
            if get is None:
                continue
            rows = []
            for s, (ti, j, k) in enumerate(slots):
                f = node.in_factors[s]
                if ti is not None:
                    row = list(zero)
                    row[ti] = f
                else:
                    src = d_out.get(j)
                    row = [f * x for x in src[k]] if src is not None else zero
                rows.append(row)
            D = get()
            m = len(slots)
            d_out[index] = [[sum(D[o * m + s] * rows[s][c] for s in range(m)) for c in range(n)]
                            for o in range(node.n_coupled)]
        return [d_out[j][k] if j in d_out else zero for j, k in self._torn_src]

    def _newton(self, U: list, r: list) -> list:
        """U - (J - I)^-1 r for the interface Jacobian J of the last sweep."""
        A = self._interface_jacobian()
        n = len(U)
        for i in range(n):
            A[i] = list(A[i])
            A[i][i] -= 1.0
        if n == 1:
            return [U[0] - r[0] / A[0][0]] if A[0][0] != 0.0 else [U[0] + r[0]]
        try:
            dU = np.linalg.solve(np.array(A), np.array(r)).tolist()
        except np.linalg.LinAlgError:  # singular: a plain fixed-point update
            return [a + b for a, b in zip(U, r)]
        return [a - d for a, d in zip(U, dU)]

    def step(self, exe) -> int:
        t, h = exe.time, exe.step_size
        nodes = exe.nodes
        plan, torn = self._plan, self._torn_slots
        states = [n.inst.get_state() for n in nodes]
        start_in = [n.gather(nodes) for n in nodes]
        u0 = [start_in[i][s] for i, s in torn]
        prev = self._prev
        q = h / self._prev_h if prev is not None else 0.0  # linear extrapolation over steps of any size
        U = [a + q * (a - b) for a, b in zip(u0, prev)] if prev is not None else list(u0)
        mode = self._mode
        omega = self.omega
        r_old = None
        hist_r, hist_new = [], []  # IQN-ILS: this step's residuals and outputs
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
                if mode == "jacobian":
                    U = self._newton(U, r)
                elif mode == "iqn-ils":
                    hist_r.append(np.array(r))
                    hist_new.append(np.array(new))
                    U = self._iqn_update(hist_r, hist_new, U, omega)
                else:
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
        if mode == "iqn-ils" and torn:
            hist_r.append(np.array(r))
            hist_new.append(np.array(new))
            self._keep(hist_r, hist_new)
        # the relaxation that converged is the best first guess for the next step
        if 0.0 < omega < 2.0:
            self.omega = omega
        self._prev, self._prev_h = u0, h
        return it

    def _iqn_update(self, hist_r, hist_new, U, omega) -> list:
        """The next torn inputs by IQN-ILS: the differences of the newest residual and output
        to the earlier ones of this step (V, W), then those of earlier steps; the least-squares
        combination of them that cancels the newest residual, applied to the outputs; plain
        relaxation by ``omega`` while there are none."""
        r, new = hist_r[-1], hist_new[-1]
        cols_v = [r - a for a in reversed(hist_r[:-1])]
        cols_w = [new - a for a in reversed(hist_new[:-1])]
        for V, W in reversed(self._reused):
            cols_v += V
            cols_w += W
        V, W = _filter_columns(cols_v, cols_w, r.size)
        if V is None:
            return [a + omega * b for a, b in zip(U, r.tolist())]
        alpha = np.linalg.lstsq(V, -r, rcond=None)[0]
        return (new + W @ alpha).tolist()

    def _keep(self, hist_r, hist_new) -> None:
        """This step's residual and output differences, for the next REUSE_STEPS steps."""
        if len(hist_r) < 2:
            return
        V = [b - a for a, b in zip(hist_r[:-1], hist_r[1:])]
        W = [b - a for a, b in zip(hist_new[:-1], hist_new[1:])]
        self._reused.append((V, W))
        del self._reused[:-REUSE_STEPS]


def _filter_columns(cols_v, cols_w, m: int):
    """At most ``m`` of the columns, newest first, each with at least IQN_FILTER of its norm
    outside the span of those kept before it (modified Gram-Schmidt): (V, W) or (None, None)."""
    kept_v, kept_w, basis = [], [], []
    for v, w in zip(cols_v, cols_w):
        norm = float(np.linalg.norm(v))
        if norm == 0.0:
            continue
        q = v.copy()
        for b in basis:
            q -= (b @ q) * b
        left = float(np.linalg.norm(q))
        if left <= IQN_FILTER * norm:
            continue
        basis.append(q / left)
        kept_v.append(v)
        kept_w.append(w)
        if len(kept_v) == m:
            break
    if not kept_v:
        return None, None
    return np.column_stack(kept_v), np.column_stack(kept_w)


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


#: The algorithms by name (the scenario's ``[run] algorithm``), in the order documented.
ALGORITHMS = tuple(c.name for c in (Jacobi, GaussSeidel, Iterative, Auto, Adaptive))


def make_algorithm(run, names: list[str]) -> Algorithm:
    """The algorithm of a scenario's run settings ``run`` (validated), for instances ``names``."""
    order = [names.index(n) for n in run.order] if run.order else list(range(len(names)))
    if run.algorithm == Jacobi.name:
        return Jacobi()
    if run.algorithm == GaussSeidel.name:
        return GaussSeidel(order)
    if run.algorithm == Auto.name:
        return Auto(run.tolerance, run.max_iterations, run.relaxation, order, run.acceleration)
    if run.algorithm == Adaptive.name:
        return Adaptive(run.tolerance, run.max_iterations, run.relaxation, order, run.acceleration,
                        run.error_tolerance, run.step, run.max_step)
    return Iterative(run.tolerance, run.max_iterations, run.relaxation, order, run.acceleration)
