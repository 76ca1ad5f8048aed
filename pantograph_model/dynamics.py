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
from scipy.linalg import expm

from .lumped import LumpedPantograph
from .parameters import PantographParameters
from .stepping import StepError, TimeStepper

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
        How the wire height is held over a step (see :data:`~pantograph_model.stepping.HOLD_MODES`).
    """

    input_names = ("z_wire",)
    output_names = ("F_contact", "z_head")
    _state_attrs = ("_X", "_contact")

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
        self.z_wire0 = float(z_wire0)
        self.z_head0 = self.z_wire0 + params.F_static / kh
        # augmented state [x, dz0, dz1, 1]: a step is one product with [Phi, G0, G1, Gc]
        self._X = np.zeros(2 * n + 3)
        self._X[-1] = 1.0
        self._contact = params.F_static > 0
        self._inputs = np.array([self.z_wire0])
        self._prev_inputs = self._inputs.copy()

    # -- discretisation ----------------------------------------------------------------------
    def _disc(self, contact: bool, h: float):
        """(Phi, G0, G1, Gc): X(h) = Phi X0 + G0 u0 + G1 u1 + Gc, u ramping linearly u0 -> u1."""
        key = (contact, h)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        A, B = self._A[contact], self._B[contact]
        m = A.shape[0]
        # Van Loan: expm of [[A h, B_u h, B_c h, 0], [0, 0, 0, I], ...] for a ramp input
        big = np.zeros((m + 3, m + 3))
        big[:m, :m] = A * h
        big[:m, m] = B[:, 0] * h       # u
        big[:m, m + 1] = B[:, 1] * h   # constant 1
        big[m, m + 2] = 1.0            # u = u0 + (u1 - u0) s/h : the ramp state
        E = expm(big)
        Phi = E[:m, :m]
        Gu = E[:m, m]        # response to a held unit u
        Gr = E[:m, m + 2]    # response to the unit ramp (u1 - u0)
        Gc = E[:m, m + 1]
        out = np.column_stack([Phi, Gu - Gr, Gr, Gc])  # u0 (Gu - Gr) + u1 Gr
        if len(self._cache) < 64:
            self._cache[key] = out
        return out

    @property
    def x(self) -> np.ndarray:
        """Displacements and velocities of the masses from the static state [m, m/s]."""
        return self._X[:-3]

    def _advance(self, x, contact, h, dz0, dz1):
        X = self._X.copy()
        X[:-3], X[-3], X[-2] = x, dz0, dz1
        return self._disc(contact, h) @ X

    def _gap(self, x, dz) -> float:
        return self.params.F_static + self.params.k_h * (x[0] - dz)

    # -- the contract ---------------------------------------------------------------------------
    def _step_impl(self, h: float) -> None:
        z1 = float(self._inputs[0])
        z0 = float(self._prev_inputs[0]) if self.hold == "foh" else z1
        dz0, dz1 = z0 - self.z_wire0, z1 - self.z_wire0
        X = self._X
        contact = self._gap(X, dz0) > 0.0
        # fast path: no contact switch within the step (the usual case)
        hit = self._cache.get((contact, h))
        if hit is not None:
            X[-3], X[-2] = dz0, dz1
            xe = hit @ X
            if (self._gap(xe, dz1) > 0.0) == contact:
                X[:-3] = xe
                self._contact = contact
                return
        x, t_done = X[:-3].copy(), 0.0
        for _ in range(8):  # at most a few switches per step
            rem = h - t_done
            u0 = dz0 + (dz1 - dz0) * t_done / h
            xe = self._advance(x, contact, rem, u0, dz1)
            if (self._gap(xe, dz1) > 0.0) == contact:
                x, t_done = xe, h
                break
            # bisection for the switch time in (0, rem)
            lo, hi = 0.0, rem
            while hi - lo > _SWITCH_TOL * h:
                mid = 0.5 * (lo + hi)
                um = u0 + (dz1 - dz0) * mid / h
                xm = self._advance(x, contact, mid, u0, um)
                if (self._gap(xm, um) > 0.0) == contact:
                    lo = mid
                else:
                    hi = mid
            if hi >= rem:  # numerically at the end
                x, t_done = xe, h
                break
            um = u0 + (dz1 - dz0) * hi / h
            x = self._advance(x, contact, hi, u0, um)
            t_done += hi
            contact = not contact
        else:
            raise StepError(f"contact chatters: more than 8 switches in one step at t = {self.time:.6g} s")
        X[:-3] = x
        self._contact = self._gap(x, dz1) > 0.0

    def outputs(self) -> np.ndarray:
        """(F_contact, z_head) for the current state and the current wire-height input."""
        y0 = float(self._X[0])
        F = self.params.F_static + self.params.k_h * (y0 - (float(self._inputs[0]) - self.z_wire0))
        return np.array([F if F > 0.0 else 0.0, self.z_head0 + y0])

    @property
    def in_contact(self) -> bool:
        return self._contact
