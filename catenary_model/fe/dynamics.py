"""HHT-alpha time integration of the FE catenary with slackening droppers.

    M a + C v + K u = F(t),   C = alpha_R M + beta_R K   (the paper's Eq. 1)

about the static configuration, by the HHT-alpha method (paper: alpha = -0.05,
beta = (1 - alpha)^2 / 4, gamma = 1/2 - alpha). The effective matrix
K_eff = M / (beta dt^2) + (1 + alpha) gamma / (beta dt) C + (1 + alpha) K is factorised once.
A dropper whose static tension would be overcome goes slack: its stiffness is taken out of
the step exactly by a low-rank (Woodbury) correction with precomputed K_eff^-1 columns, and
the set of slack droppers is iterated within the step until it is consistent, so no dropper
ever carries compression. Contact forces move along the contact wire and are spread to the
nodes with the Hermite shape functions; the same functions give the wire height at the
contact points.

:class:`FEDynamics` combines the scheme of a step size and its solves
(:class:`~.hht_scheme.HHTScheme`), the contact points' geometry
(:class:`~.moving_loads.MovingLoads`) and the slack droppers
(:class:`~.slack_droppers.SlackDroppers`); this module holds the step itself.

The contact forces at the end of a step are the stepper's inputs (a co-simulation), or come
from a *contact law* solved inside the step with everything else (the monolithic solver of
:mod:`.monolithic`): the step's displacement at the contact points is ``w_free + C F`` for
forces F, and the law returns F from C and w_free.
"""
from __future__ import annotations

from typing import Protocol

import numpy as np
import scipy.sparse.linalg as spla

from pcosim_base import ParameterError, require_in_range, require_positive
from pantograph_model.parameters import MAX_STATIC_UPLIFT
from pcosim_base.stepping import StepError, TimeStepper

from .assembly import FEModel
from .hht import HHT_PAPER
from .hht_scheme import HHTScheme
from .moving_loads import MovingLoads, check_speed
from .slack_droppers import SlackDroppers

__all__ = ["FEDynamics", "ContactLaw"]


class ContactLaw(Protocol):
    """How contact forces follow from the catenary's response within a step."""

    def forces(self, compliance: np.ndarray, w_free: np.ndarray) -> np.ndarray:
        """Contact forces F [N] at t_n+1, given that the wire's displacement at the contact
        points at t_n+1 is ``w_free + compliance @ F`` [m] (compliance: n x n, [m/N])."""


class FEDynamics(HHTScheme, MovingLoads, SlackDroppers, TimeStepper):
    """The FE catenary under moving contact forces, stepped by HHT-alpha.

    Inputs: the contact forces [N] (> 0 up) of the pantographs; outputs: the wire's
    displacement from its static configuration at each contact point [m]. Contact point i
    runs at ``x0 + offsets[i] + v t``. HHT weighs the loads at both ends of the step: with
    ``hold="zoh"`` the input is held over the step, with "foh" (and "quadratic", which HHT
    cannot use beyond the end values) it is the value at the end of the step.

    Parameters
    ----------
    model : FEModel
    h : float
        Time step [s]: K_eff is factorised for it; a step of another size factorises it for
        that size (once per size) and re-expresses the predictors, the motion kept.
    v : float
        Speed [m/s].
    x0 : float
        Position of the trailing (or only) contact point at t = 0 [m].
    offsets : sequence of float
        Offsets of the contact points from it [m] (e.g. (L, 0) for a leading and a trailing one).
    initial_forces : sequence of float
        Contact forces [N] the line is in static equilibrium with at t = 0.
    contact_law : ContactLaw or None
        None: the contact forces are the inputs. Otherwise the law gives them inside every
        step (with ``hold="foh"``), and they become the inputs (:attr:`contact_forces`).
    """

    _state_attrs = ("u", "_pred", "slack", "_step_units", "h")
    _mutable_state = ()

    def __init__(self, model: FEModel, h: float = 1e-3, v: float = 0.0, x0: float = 0.0,
                 offsets=(0.0,), initial_forces=None, hht: dict | None = None,
                 max_slack_iterations: int = 20, hold: str = "foh",
                 contact_law: ContactLaw | None = None) -> None:
        n = len(offsets)
        self.input_names = tuple(f"F_contact_{i + 1}" for i in range(n))
        self.output_names = tuple(f"w_{i + 1}" for i in range(n))
        super().__init__(hold="foh" if hold == "quadratic" else hold)
        self.model = model
        self.h = require_positive("h", h)
        self.v, self.x0 = check_speed(model, v), float(x0)
        self.offsets = np.asarray(offsets, dtype=float)
        if contact_law is not None and self.hold != "foh":
            raise ParameterError(f"a contact law needs hold 'foh' (got {hold!r})")
        self.contact_law = contact_law
        self._elem_cache: dict = {}
        c = {**HHT_PAPER, **(hht or {})}
        self.a_hht, self.b_hht, self.g_hht = c["alpha"], c["beta"], c["gamma"]
        if not -1 / 3 <= self.a_hht <= 0:
            raise ParameterError(f"parameter 'alpha' (HHT) must be in [-1/3, 0] (got {self.a_hht:g})")
        self.max_slack_iterations = max_slack_iterations
        d = model.design.damping
        self.aR, self.bR = d.alpha, d.beta
        self._M = model.M.tocsr()
        # droppers: b_j = e_contact - e_carrier; K holds k_j b_j b_j^T; slack removes it.
        self._dk = model.dropper_k
        self._T0 = model.config.dropper_tension
        self._dd = model.dropper_dofs
        self._schemes: dict = {}
        self._use_scheme(self.h)
        self._base_cache = None
        self._step_units = None  # the last step's responses to unit contact forces
        # state: static equilibrium under the initial forces at the start positions
        F0 = np.zeros(n) if initial_forces is None else np.asarray(initial_forces, dtype=float)[:n]
        for F in F0:  # the pantographs' mean forces: the pantographs' own range
            require_in_range("F_mean", F, 0.0, MAX_STATIC_UPLIFT, "N")
        self._inputs = F0.copy()
        self._prev_inputs = F0.copy()
        self._prev2_inputs = F0.copy()
        f = self._load(0.0, F0)
        self.u = spla.spsolve(model.K.tocsc(), f)
        self._pred = self._predictors_at_rest(self.u)
        self.slack = np.zeros(self._dd.shape[0], dtype=bool)
        if np.any(self.dropper_tension() < 0):
            raise StepError("the initial forces put droppers in compression: start from a smaller force")

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        if self._schemes.get(self.h, (None, None, None))[2] is not self._lu:
            self._use_scheme(self.h)

    # -- the step ---------------------------------------------------------------------------------
    def _step_impl(self, h: float) -> None:
        self._check_step(h)
        if self.contact_law is not None:
            self._step_with_law()
            return
        u_base, units, force_of = self._base()
        self._step_units = units
        F = self._inputs
        if not self.slack.any() and self._T0.size:
            # the droppers' forces are linear in the contact forces: if none turns into a push,
            # the step is done without touching the droppers (the usual retry of a step)
            T = force_of[0] + force_of[1] @ F
            if not np.any(T < -1e-9 * self._T0):
                self._commit(self._add_units(u_base, units, F), self.slack)
                self._T_of = (self.u, T)  # the droppers' forces of the new state
                return
        u0 = self._add_units(u_base, units, F)
        u_new, slack = self._settle_slack(lambda s: self._with_slack(u0, s))
        self._commit(u_new, slack)

    def _step_with_law(self) -> None:
        """The step with the contact forces from :attr:`contact_law`: the catenary without
        the new forces, its local response to a unit force at each contact point, and the
        law's forces, with the slack droppers iterated to consistency around all three."""
        a = self.a_hht
        t0, t1 = self.time, self.time + self.h
        u_a0 = self._base_solve(self._load_terms(t0, -a * self._prev_inputs))
        units = [self.unit_response(x1, x0, 1 + a, 0.0)  # K_eff^-1 of (1 + alpha) N_i: local windows
                 for x0, x1 in zip(self.positions(t0), self.positions(t1))]
        elems = [self._element(x) for x in self.positions(t1)]
        n = self.model.n_dof
        self._step_units = units

        def at_contacts(vec, i0=0):  # N_i^T vec for every contact point (vec from dof i0 on)
            out = np.zeros(len(elems))
            for i, (d, N) in enumerate(elems):
                ok = (d >= 0) & (d - i0 >= 0) & (d - i0 < vec.size)
                out[i] = N[ok] @ vec[d[ok] - i0]
            return out

        def full(unit):
            i0, i1, z = unit
            v = np.zeros(n)
            v[i0:i1] = z
            return v

        found = {}

        def solve(slack):
            u_a = self._with_slack(u_a0, slack)
            if slack.any():  # the responses through the slack droppers' Woodbury correction
                Zs = [(0, n, self._woodbury(full(un), slack)) for un in units]
            else:
                Zs = units
            C = np.column_stack([at_contacts(z, i0) for i0, _, z in Zs])  # C_ij = N_i^T Zs_j
            F = found["F"] = self.contact_law.forces(C, at_contacts(u_a))
            u = u_a.copy()
            for (i0, i1, z), Fj in zip(Zs, F):
                u[i0:i1] += Fj * z
            return u

        u_new, slack = self._settle_slack(solve)
        self._commit(u_new, slack)
        self._inputs = np.asarray(found["F"], dtype=float)

    def step_jacobian(self) -> np.ndarray:
        """d w_i(t_n+1) / d F_j of the last step, (n, n) [m/N]: the compliance at the contact
        points over the step, N_i^T of the step's response to a unit force at point j,
        through the slack droppers' Woodbury correction if any are slack at its end."""
        n = len(self.offsets)
        units = self._step_units
        if units is None:
            return np.zeros((n, n))
        hit = self.__dict__.get("_jac")
        if hit is not None and hit[0] is self.u:
            return hit[1]
        if self.slack.any():
            full = []
            for i0, i1, z in units:
                v = np.zeros(self.model.n_dof)
                v[i0:i1] = z
                full.append((0, v.size, self._woodbury(v, self.slack)))
            units = full
        C = np.empty((n, n))
        for i, x in enumerate(self.positions(self.time)):
            dofs, N = self._element(x)
            for j, (i0, i1, z) in enumerate(units):
                ok = (dofs >= i0) & (dofs < i1)
                C[i, j] = N[ok] @ z[dofs[ok] - i0]
        self._jac = (self.u, C)  # the state's displacements are replaced, never changed in place
        return C

    @property
    def contact_forces(self) -> np.ndarray:
        """The contact forces of the last step [N] (the inputs, or the contact law's)."""
        return self._inputs.copy()

    @staticmethod
    def _add_units(u_base, units, F) -> np.ndarray:
        u = u_base.copy()
        for (i0, i1, z), Fi in zip(units, F):
            u[i0:i1] += Fi * z
        return u

    def _base(self):
        """The step's solution without the new contact forces, and its response to a unit force
        at each contact point (local: K_eff^-1 of a point load decays within a few elements).
        Cached for the state it was computed from: a co-simulation master that restores the
        state and retries the step with other forces pays no further solve."""
        c = self._base_cache
        key = (self.u, self._pred, self.slack, self._prev_inputs, self._inputs if self.hold == "zoh" else None)
        if c is not None and c[0] == self.time and all(a is b for a, b in zip(c[1], key)):
            self._new_pred, self._vhat = c[3]
            return c[2]
        # (the droppers' forces at t_n+1 as T_base + T_unit @ F, for the fast path of _step_impl)
        a = self.a_hht
        t0, t1 = self.time, self.time + self.h
        if self.hold == "zoh":  # F held over the step: it weighs both ends
            f = None
            old_w = -a
        else:  # ramped: the old end is the previous input
            f = self._load_terms(t0, -a * self._prev_inputs)
            old_w = 0.0
        u_base = self._base_solve(f)
        units = [self.unit_response(x1, x0, 1 + a, old_w) for x0, x1 in zip(self.positions(t0), self.positions(t1))]
        force_of = self._dropper_force_map(u_base, units)
        self._base_cache = (self.time, key, (u_base, units, force_of), (self._new_pred, self._vhat))
        return u_base, units, force_of

    def _commit(self, u_new: np.ndarray, slack: np.ndarray) -> None:
        self.u, self._pred, self.slack = u_new, self._new_pred, slack

    def outputs(self) -> np.ndarray:
        return self.wire_displacement()

    def support_uplift(self) -> np.ndarray:
        """Current vertical displacement of the contact wire at every support [m]."""
        d = self._support_dofs
        return np.where(d >= 0, self.u[np.maximum(d, 0)], 0.0)

    @property
    def _support_dofs(self) -> np.ndarray:
        d = self.__dict__.get("_sdofs")
        if d is None:
            xc = self.model.x_contact
            idx = np.searchsorted(xc, self.model.config.support_x)
            d = self._sdofs = self.model.contact_dof[np.clip(idx, 0, xc.size - 1)]
        return d
