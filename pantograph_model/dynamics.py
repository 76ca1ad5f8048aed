"""Time integration of a lumped pantograph in penalty contact with the wire.

Coordinates ``y`` are the mass displacements from the static equilibrium in contact with the
first wire height ``z_w0`` under the static uplift ``F_s`` (so the start carries exactly F_s).
The would-be contact force is ``g = F_s + k_h (y_head - (z_w - z_w0))`` and the contact force
``F = max(0, g)`` (F > 0 pushes the pantograph down). Between contact switches the motion is
linear, so each step is integrated exactly (matrix exponential, the input held or ramped);
a switch inside a step is located by bisection on the gap and the step is split there.
"""
from __future__ import annotations

import numpy as np
from pcosim_base.matrix_exponential import expm

from .lumped import LumpedPantograph
from .parameters import PantographParameters
from pcosim_base.stepping import StepError, TimeStepper

__all__ = ["PantographDynamics"]

_SWITCH_TOL = 1e-9  # relative position of a contact switch inside a step


class PantographDynamics(TimeStepper):
    """A lumped pantograph, uplift ``F_static`` on the lowest mass, penalty contact with loss.

    Parameters
    ----------
    params : PantographParameters
    z_wire0 : float
        First wire height [m]: the head starts in static contact with it.
    hold : {"zoh", "foh"}
        How the wire height is held over a step (see :data:`~pcosim_base.stepping.HOLD_MODES`).
    """

    input_names = ("z_wire",)
    output_names = ("F_contact", "z_head")
    _state_attrs = ("_X", "_contact", "_ratio")
    _mutable_state = ("_X",)

    def __init__(self, params: PantographParameters, z_wire0: float = 0.0, hold: str = "zoh") -> None:
        super().__init__(hold=hold)
        self.params = params
        self.model = LumpedPantograph(params)
        n = self.model.n
        M, C, K = self.model.M, self.model.C, self.model.K
        kh = params.k_h
        e0 = self.model.head
        Minv = np.diag(1.0 / np.diag(M))
        # Two linear regimes, first-order form X' = A X + B [dz_w, 1]:
        #   contact: M y'' + C y' + (K + kh e0 e0^T) y = kh dz_w e0
        #   free:    M y'' + C y' + K y = F_s e0          (the contact force F_s is gone)
        self._A, self._B = {}, {}
        for contact in (True, False):
            Keff = K + (kh * np.outer(e0, e0) if contact else 0.0)
            A = np.zeros((2 * n, 2 * n))
            A[:n, n:] = np.eye(n)
            A[n:, :n] = -Minv @ Keff
            A[n:, n:] = -Minv @ C
            B = np.zeros((2 * n, 2))
            B[n:, 0] = Minv @ (kh * e0) if contact else 0.0
            B[n:, 1] = 0.0 if contact else Minv @ (params.F_static * e0)
            self._A[contact], self._B[contact] = A, B
        self._cache: dict = {}
        self._step_cache: dict = {}
        self.z_wire0 = float(z_wire0)
        self.z_head0 = self.z_wire0 + params.F_static / kh
        # augmented state [x, dz_(n-1), dz_n, dz_(n+1), 1]: a step is one matrix product
        self._X = np.zeros(2 * n + 4)
        self._X[-1] = 1.0
        self._contact = params.F_static > 0
        self._ratio = 1.0  # the step before the last over the last (the quadratic hold's spacing)
        self._inputs = np.array([self.z_wire0])
        self._prev_inputs = self._inputs.copy()
        self._prev2_inputs = self._inputs.copy()

    # -- discretisation ----------------------------------------------------------------------
    def _expm_blocks(self, contact: bool, h: float):
        """Phi and the responses R0, R1, R2 to inputs 1, tau, tau^2 (tau = s/h) and Gc to the
        constant load, by one matrix exponential (Van Loan's chain of integrators)."""
        A, B = self._A[contact], self._B[contact]
        m = A.shape[0]
        big = np.zeros((m + 4, m + 4))
        big[:m, :m] = A * h
        big[:m, m] = B[:, 0] * h       # w1 drives the input: w1 = 1, tau or tau^2 / 2
        big[m, m + 1] = 1.0            # w1' = w2
        big[m + 1, m + 2] = 1.0        # w2' = w3
        big[:m, m + 3] = B[:, 1] * h   # the constant load
        E = expm(big)
        return E[:m, :m], E[:m, m], E[:m, m + 1], 2.0 * E[:m, m + 2], E[:m, m + 3]

    def _disc(self, contact: bool, h: float):
        """[Phi, G0, G1, Gc] for an input ramping linearly u0 -> u1 over a (sub)step h."""
        key = ("piece", contact, h)
        hit = self._cache.get(key)
        if hit is None:
            Phi, R0, R1, _, Gc = self._expm_blocks(contact, h)
            hit = np.column_stack([Phi, R0 - R1, R1, Gc])
            if len(self._cache) < 64:
                self._cache[key] = hit
        return hit

    def _full(self, contact: bool, h: float, rho: float = 1.0):
        """[Phi, W_(n-1), W_n, W_(n+1), Gc] for a whole step with this stepper's input hold
        (quadratic: the sample before the step's start at tau = -rho)."""
        key = (contact, h, rho if self.hold == "quadratic" else 1.0)
        hit = self._step_cache.get(key)
        if hit is None:
            Phi, R0, R1, R2, Gc = self._expm_blocks(contact, h)
            zero = np.zeros_like(R0)
            if self.hold == "zoh":  # the sample set at the start is held
                w = (zero, zero, R0)
            elif self.hold == "foh":  # u_n + (u_(n+1) - u_n) tau
                w = (zero, R0 - R1, R1)
            else:  # the parabola through tau = -rho, 0, 1
                w = ((R2 - R1) / (rho * (1.0 + rho)), R0 + (1.0 / rho - 1.0) * R1 - R2 / rho,
                     (rho * R1 + R2) / (1.0 + rho))
            hit = np.column_stack([Phi, *w, Gc])
            if len(self._step_cache) < 64:
                self._step_cache[key] = hit
        return hit

    @property
    def x(self) -> np.ndarray:
        """Displacements and velocities of the masses from the static state [m, m/s]."""
        return self._X[:-4]

    def _advance(self, x, contact, h, u0, u1):
        return self._disc(contact, h) @ np.concatenate([x, (u0, u1, 1.0)])

    def _gap(self, x, dz) -> float:
        return self.params.F_static + self.params.k_h * (x[0] - dz)

    def _input_curve(self, dzm, dz0, dz1, rho: float = 1.0):
        """The wire-height input over the step as a function of tau in [0, 1] (quadratic:
        the parabola through dzm at tau = -rho, dz0 at 0 and dz1 at 1)."""
        if self.hold == "zoh":
            return lambda tau: dz1
        if self.hold == "foh":
            return lambda tau: dz0 + (dz1 - dz0) * tau
        c2 = (dzm - dz0 + rho * (dz1 - dz0)) / (rho * (1.0 + rho))
        c1 = dz1 - dz0 - c2
        return lambda tau: dz0 + (c1 + c2 * tau) * tau

    # -- the contract ---------------------------------------------------------------------------
    def _step_impl(self, h: float) -> None:
        rho = self._ratio = self.step_ratio(h)
        w0 = self.z_wire0
        dz1 = float(self._inputs[0]) - w0
        dz0 = float(self._prev_inputs[0]) - w0
        dzm = float(self._prev2_inputs[0]) - w0
        X = self._X
        contact = self._gap(X, dz1 if self.hold == "zoh" else dz0) > 0.0
        # fast path: no contact switch within the step (the usual case)
        X[-4], X[-3], X[-2] = dzm, dz0, dz1
        xe = self._full(contact, h, rho) @ X
        if (self._gap(xe, dz1) > 0.0) == contact:
            X[:-4] = xe
            self._contact = contact
            return
        u = self._input_curve(dzm, dz0, dz1, rho)
        # a switch inside the step: exact pieces for a ramp between points of the input curve
        x, t_done = X[:-4].copy(), 0.0
        for _ in range(8):  # at most a few switches per step
            rem = h - t_done
            ua = u(t_done / h)
            xe = self._advance(x, contact, rem, ua, dz1)
            if (self._gap(xe, dz1) > 0.0) == contact:
                x, t_done = xe, h
                break
            lo, hi = 0.0, rem  # bisection for the switch time in (0, rem)
            while hi - lo > _SWITCH_TOL * h:
                mid = 0.5 * (lo + hi)
                um = u((t_done + mid) / h)
                xm = self._advance(x, contact, mid, ua, um)
                if (self._gap(xm, um) > 0.0) == contact:
                    lo = mid
                else:
                    hi = mid
            if hi >= rem:  # numerically at the end
                x, t_done = xe, h
                break
            x = self._advance(x, contact, hi, ua, u((t_done + hi) / h))
            t_done += hi
            contact = not contact
        else:
            raise StepError(f"contact chatters: more than 8 switches in one step at t = {self.time:.6g} s")
        X[:-4] = x
        self._contact = self._gap(x, dz1) > 0.0

    def step_jacobian(self) -> np.ndarray:
        """d(F_contact, z_head)/d z_wire at the end of the last step, (2, 1): the head's
        response to the wire's end sample through the step's discretisation of the regime
        it ended in, and the penalty spring's direct -k_h; no force out of contact."""
        h = self.last_step
        if h is None:
            return np.zeros((2, 1))
        dy = float(self._full(self._contact, h, self._ratio)[0, -2])  # the column of the newest input sample
        dF = self.params.k_h * (dy - 1.0) if self.outputs()[0] > 0.0 else 0.0
        return np.array([[dF], [dy]])

    def outputs(self) -> np.ndarray:
        """(F_contact, z_head) for the current state and the current wire-height input."""
        y0 = float(self._X[0])
        F = self.params.F_static + self.params.k_h * (y0 - (float(self._inputs[0]) - self.z_wire0))
        return np.array([F if F > 0.0 else 0.0, self.z_head0 + y0])

    @property
    def in_contact(self) -> bool:
        return self._contact
