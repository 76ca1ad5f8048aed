"""Monolithic FE catenary + lumped pantographs in one implicit HHT system.

The reference the co-simulation is checked against: the catenary (:class:`FEDynamics`, the
paper's Eq. 1), every pantograph's chain (Eq. 18's M, C, K) and the penalty contact

    F_i = k_h (z_head,i - z_wire(x_i)),  F_i = 0 when that is negative (loss of contact),

are advanced together by the same HHT-alpha step, so nothing lags: the step solves

    K_eff,c u = rhs_c + (1 + alpha) sum_i F_i N_i         (catenary, N_i: Hermite load vector)
    K_eff,p y_i = rhs_p,i - (1 + alpha) (F_i - F_s) e_head  (pantograph i, from its static state)

with F_i from the contact law at t_n+1. Both are linear in F, so with one banded solve for
the catenary's right-hand side and a local one for each contact load vector, the contact
forces come from a (n_p x n_p) system: the pantographs and the contact law are the
catenary stepper's :class:`~.dynamics.ContactLaw`, and the contact set (loss) and the slack
droppers are iterated to consistency inside the step.
"""
from __future__ import annotations

import numpy as np

from pantograph_model.lumped import LumpedPantograph
from pantograph_model.parameters import PantographParameters
from pcosim_base.stepping import StepError, TimeStepper

from .assembly import FEModel
from .dynamics import FEDynamics

__all__ = ["FEMonolithic"]


class FEMonolithic(TimeStepper):
    """FE catenary with ``len(offsets)`` identical pantographs, solved as one system.

    Pantograph i runs at ``x0 + offsets[i] + v t``; each carries the uplift
    ``pantograph.F_static`` and starts in static contact with the line, which starts in static
    equilibrium under those forces. Outputs: the contact forces [N], then the wire heights at
    the contact points [m].
    """

    input_names = ()
    _state_attrs = ("_y", "_yv", "_ya", "_F", "_contact")
    _mutable_state = ()

    def __init__(self, model: FEModel, pantograph: PantographParameters, h: float = 1e-3, v: float = 0.0,
                 x0: float = 0.0, offsets=(0.0,), hht: dict | None = None) -> None:
        n = len(offsets)
        self.output_names = tuple(f"F_contact_{i + 1}" for i in range(n)) + tuple(
            f"z_wire_{i + 1}" for i in range(n))
        super().__init__(hold="foh")
        self._inputs = np.zeros(0)
        self._prev_inputs = self._prev2_inputs = self._inputs
        Fs = pantograph.F_static
        if not Fs > 0:
            raise StepError(f"parameter 'F_static' must be > 0 N for a pantograph in contact (got {Fs:g})")
        self.cat = FEDynamics(model, h=h, v=v, x0=x0, offsets=offsets, initial_forces=[Fs] * n,
                              hht=hht, hold="foh", contact_law=self)
        self.h = self.cat.h
        self.n_p = n
        self.pan = LumpedPantograph(pantograph)
        self.k_h, self.F_s = pantograph.k_h, Fs
        c = self.cat
        dt, a, b, g = c.h, c.a_hht, c.b_hht, c.g_hht
        P = self.pan
        self._Kp_eff_inv = np.linalg.inv(P.M / (b * dt**2) + (1 + a) * g / (b * dt) * P.C + (1 + a) * P.K)
        self._gp = self._Kp_eff_inv @ P.head  # head response to a unit head force
        # state: every pantograph in its static state (y = 0), the forces F_s
        nm = P.n
        self._y, self._yv, self._ya = np.zeros((n, nm)), np.zeros((n, nm)), np.zeros((n, nm))
        self._F = np.full(n, Fs)
        self._contact = np.ones(n, dtype=bool)
        self.z_wire0 = self.wire_height(0.0, c.u)
        self.z_head0 = self.z_wire0 + Fs / self.k_h

    def positions(self, t: float | None = None) -> np.ndarray:
        return self.cat.positions(self.time if t is None else t)

    def wire_height(self, t: float, u: np.ndarray) -> np.ndarray:
        x = self.positions(t)
        return self.cat.model.config.contact_height(x) + self.cat.wire_displacement(t, u)

    def _step_impl(self, h: float) -> None:
        c = self.cat
        dt, a, b, g = c.h, c.a_hht, c.b_hht, c.g_hht
        # pantographs: HHT predictors; the head force -(F - F_s) enters as (1+a) at t_n+1, -a at t_n
        P = self.pan
        y, yv, ya = self._y, self._yv, self._ya
        ahat = (y + dt * yv) / (b * dt**2) + (0.5 - b) / b * ya
        vhat = g / (b * dt) * (y + dt * yv) + g * dt * (0.5 - b) / b * ya - yv - dt * (1 - g) * ya
        rhs_p = (ahat @ P.M.T + ((1 + a) * vhat + a * yv) @ P.C.T + a * y @ P.K.T
                 + np.outer((1 + a) * self.F_s + a * (self._F - self.F_s), P.head))
        y_a = self._y_free = rhs_p @ self._Kp_eff_inv.T  # the pantographs with F_n+1 = 0
        self._z0_next = c.model.config.contact_height(self.positions(self.time + dt))
        c.step(h)  # the catenary's step asks forces() for the contact forces
        F = c.contact_forces
        y_new = y_a - (1 + a) * np.outer(F, self._gp)
        self._ya = y_new / (b * dt**2) - ahat
        self._yv = g / (b * dt) * y_new - vhat
        self._y, self._F, self._contact = y_new, F, F > 0

    def forces(self, compliance: np.ndarray, w_free: np.ndarray) -> np.ndarray:
        """The contact law (:class:`~.dynamics.ContactLaw`): F_i = k_h (z_head,i - z_wire,i) at
        t_n+1, or 0 where that is negative, with the heads' response to F within the step."""
        a = self.cat.a_hht
        A = np.eye(self.n_p) * (1 + self.k_h * (1 + a) * self._gp[0]) + self.k_h * compliance
        r = self.k_h * (self.z_head0 + self._y_free[:, 0] - self._z0_next - w_free)
        return self._contact_forces(A, r)

    def _contact_forces(self, A: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Solve A F = r with F_i = 0 where contact is lost (r_i - sum A_ij F_j <= 0 there):
        the active set is iterated from the current one (at most 2^n_p sets)."""
        active = self._contact.copy()
        for _ in range(2 ** self.n_p + 1):
            F = np.zeros(self.n_p)
            if active.any():
                F[active] = np.linalg.solve(A[np.ix_(active, active)], r[active])
            gap = r - A @ F  # > 0: the head would push through the wire with F = 0 there
            new = np.where(active, F > 0, gap > 0)
            if np.array_equal(new, active):
                return F
            active = new
        raise StepError(f"the contact set does not settle at t = {self.time + self.h:.6g} s")

    def outputs(self) -> np.ndarray:
        return np.concatenate([self._F, self.wire_height(self.time, self.cat.u)])

    def get_state(self) -> dict:
        return {"self": super().get_state(), "cat": self.cat.get_state()}

    def set_state(self, state: dict) -> None:
        super().set_state(state["self"])
        self.cat.set_state(state["cat"])

    @property
    def contact_forces(self) -> np.ndarray:
        return self._F.copy()

    def support_uplift(self) -> np.ndarray:
        return self.cat.support_uplift()
