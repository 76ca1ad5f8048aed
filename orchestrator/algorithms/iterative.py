"""Iterative (strong) coupling: :class:`Iterative` repeats each step from saved states until
the torn inputs are consistent, updating them by one of the :data:`ACCELERATIONS` (Newton
steps with the interface Jacobian composed from the FMUs' step derivatives, IQN-ILS
interface quasi-Newton, Aitken relaxation).
"""
from __future__ import annotations

import numpy as np

from pcosim_base import InputError

from .base import INPUT_INTERPOLATION, Algorithm

__all__ = ["Iterative", "ROUNDING_FLOOR", "ACCELERATIONS", "REUSE_STEPS", "IQN_FILTER"]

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
        if n == 1:
            return self._interface_derivative()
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

    def _interface_derivative(self) -> list:
        """:meth:`_interface_jacobian` of one torn input (one contact point), in scalars: the
        same products and sums in the same order, without the lists."""
        d_out = {}
        for node, slots, index in self._plan:
            get = self._jac.get(index)
            if get is None:
                continue
            factors = node.in_factors
            rows = [factors[s] if ti is not None else (factors[s] * d_out[j][k] if j in d_out else 0.0)
                    for s, (ti, j, k) in enumerate(slots)]
            D = get()
            m = len(slots)
            outs = []
            for o in range(node.n_coupled):
                acc = 0
                for s in range(m):
                    acc = acc + D[o * m + s] * rows[s]
                outs.append(acc)
            d_out[index] = outs
        return [[d_out[j][k]] if j in d_out else [0.0] for j, k in self._torn_src]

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
