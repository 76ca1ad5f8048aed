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
from .banded import BandedCholesky
from .elements import hermite
from .hht import HHT_PAPER, effective_weights, predictor_matrix

__all__ = ["FEDynamics", "ContactLaw", "check_speed", "speed_ratio", "RECOMMENDED_SPEED_RATIO"]


class ContactLaw(Protocol):
    """How contact forces follow from the catenary's response within a step."""

    def forces(self, compliance: np.ndarray, w_free: np.ndarray) -> np.ndarray:
        """Contact forces F [N] at t_n+1, given that the wire's displacement at the contact
        points at t_n+1 is ``w_free + compliance @ F`` [m] (compliance: n x n, [m/N])."""


#: The highest speed recommended for a line, as a fraction of its contact wire's wave speed
#: (EN 50119: at most 70 %; beyond it the wire's uplift and the force scatter grow fast).
RECOMMENDED_SPEED_RATIO = 0.7


def check_speed(model: FEModel, v: float, name: str = "v") -> float:
    """The train speed ``v`` [m/s] if >= 0 and below the contact wire's wave speed, where a
    moving load no longer meets a wave ahead of it (the response is a shock), else
    :class:`ParameterError` naming the parameter ``name``. Above
    :data:`RECOMMENDED_SPEED_RATIO` of it a run is legal but unusual: see :func:`speed_ratio`."""
    v = float(v)
    c = model.design.contact_wire.wave_speed
    if not 0.0 <= v < c:
        raise ParameterError(f"parameter '{name}' must be in [0, {c:.1f}) m/s, below the contact wire's wave "
                             f"speed sqrt(T/(rho A)) (got {v:g})")
    return v


def speed_ratio(model: FEModel, v: float) -> float:
    """``v`` over the contact wire's wave speed (EN 50119 recommends at most 0.7)."""
    return float(v) / model.design.contact_wire.wave_speed


class FEDynamics(TimeStepper):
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

    # -- the scheme of a step size ----------------------------------------------------------------
    def _use_scheme(self, h: float) -> None:
        """Make the HHT scheme of steps of ``h`` the current one: K_eff's weights, its banded
        factor, the predictor matrix, the decay window of K_eff^-1 and the droppers'
        K_eff^-1 b_j (local like every column of it: kept as dense windows); made once per
        step size. The state's predictors are not touched (see :meth:`_change_step`)."""
        hit = self._schemes.get(h)
        if hit is None:
            m = self.model
            scheme = (h, self.a_hht, self.b_hht, self.g_hht, self.aR, self.bR)
            c_m, c_k = effective_weights(*scheme)
            self.h, self.c_m, self.c_k = h, c_m, c_k
            self._lu = BandedCholesky(c_m * m.M + c_k * m.K)
            self._C = predictor_matrix(*scheme)
            self.window = self._probe_window()
            Zloc = []
            for ci, ti in self._dd:
                d = np.array([v for v in (ci, ti) if v >= 0])
                i0, i1 = self._window_range(m.dof_x[d].min(), m.dof_x[d].max())
                col = np.zeros(i1 - i0)
                if ci >= 0:
                    col[ci - i0] += 1.0
                if ti >= 0:
                    col[ti - i0] -= 1.0
                Zloc.append((i0, i1, self._lu.local_solve(col, i0, i1, j0=int(d.min()))))
            hit = self._schemes[h] = (c_m, c_k, self._lu, self._C, self.window, Zloc)
        self.h = h
        self.c_m, self.c_k, self._lu, self._C, self.window, self._Zloc = hit

    def _change_step(self, h: float) -> None:
        """Go on with steps of ``h``: the state's velocities and accelerations kept, its
        Newmark predictors re-expressed for the new step (they depend on it)."""
        if h == self.h:
            return
        v, a = self.vel, self.acc
        self._use_scheme(h)
        self._pred = np.vstack([self.u / (self.b_hht * h**2) - a, self.g_hht / (self.b_hht * h) * self.u - v])

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        if self._schemes.get(self.h, (None, None, None))[2] is not self._lu:
            self._use_scheme(self.h)

    # -- geometry of the moving loads -------------------------------------------------------------
    def positions(self, t: float) -> np.ndarray:
        return self.x0 + self.offsets + self.v * t

    def _element(self, x: float):
        """(dofs, Hermite shape functions) of the contact-wire element under x; the last few
        are cached (the retries of a step and the next step ask for the same points)."""
        x = float(x)
        hit = self._elem_cache.get(x)
        if hit is not None:
            return hit
        xc = self.model.x_contact
        if not xc[0] <= x <= xc[-1]:
            raise StepError(f"contact point at x = {x:.3f} m has left the line [{xc[0]:g}, {xc[-1]:g}] m")
        e = int(min(np.searchsorted(xc, x, side="right") - 1, xc.size - 2))
        l = float(xc[e + 1] - xc[e])
        N = np.array(hermite((x - float(xc[e])) / l, l))
        rl, rr = self.model.contact_rot_dof[e]
        dofs = np.array([self.model.contact_dof[e], rl, self.model.contact_dof[e + 1], rr])
        if len(self._elem_cache) > 8:
            self._elem_cache.clear()
        self._elem_cache[x] = (dofs, N)
        return dofs, N

    def _load_terms(self, t: float, F) -> tuple[np.ndarray, np.ndarray]:
        """(dofs, values) of the nodal loads of contact forces F at time t (a few per force)."""
        dofs, vals = [], []
        for x, Fi in zip(self.positions(t), F):
            d, N = self._element(x)
            ok = d >= 0
            dofs.append(d[ok])
            vals.append(Fi * N[ok])
        return np.concatenate(dofs), np.concatenate(vals)

    def _load(self, t: float, F) -> np.ndarray:
        f = np.zeros(self.model.n_dof)
        for x, Fi in zip(self.positions(t), F):
            dofs, N = self._element(x)
            ok = dofs >= 0
            np.add.at(f, dofs[ok], Fi * N[ok])
        return f

    def wire_displacement(self, t: float | None = None, u: np.ndarray | None = None) -> np.ndarray:
        t = self.time if t is None else t
        u = self.u if u is None else u
        out = []
        for x in self.positions(t):
            dofs, N = self._element(x)
            ok = dofs >= 0
            out.append(float(N[ok] @ u[dofs[ok]]))
        return np.array(out)

    # -- droppers ---------------------------------------------------------------------------------
    def dropper_tension(self, u: np.ndarray | None = None, v: np.ndarray | None = None, slack=None) -> np.ndarray:
        """Force in every dropper [N], > 0 pulling (0 when slack): its static tension, less
        k times its shortening, less its share of the stiffness-proportional damping
        (beta_R k times the shortening rate): what a rope cannot turn into a push."""
        if u is None and v is None:  # the state: v = c_v u - vhat, by index
            hit = self.__dict__.get("_T_of")
            if hit is not None and hit[0] is self.u:  # found by the step's fast path
                return np.where(self.slack if slack is None else slack, 0.0, hit[1])
            e = self._bt_all(self.u)
            e_v = self.g_hht / (self.b_hht * self.h) * e - self._bt_all(self._pred[1])
        else:
            u = self.u if u is None else u
            e = self._bt_all(u)
            e_v = self._bt_all(self.vel if v is None else v)
        T = self._T0 - self._dk * (e + self.bR * e_v)
        return np.where(self.slack if slack is None else slack, 0.0, T)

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

    @property
    def n_droppers(self) -> int:
        return int(self._T0.size)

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

    def _dropper_force_map(self, u_base, units):
        """(T_base, T_unit): the dropper forces of the step (elastic and damping, all droppers
        taut) are T_base + T_unit @ F for contact forces F."""
        c_v = self.g_hht / (self.b_hht * self.h)  # v_n+1 = c_v u_n+1 - vhat
        k, bR = self._dk, self.bR
        e0 = self._bt_all(u_base)
        T_base = self._T0 - k * (e0 + bR * (c_v * e0 - self._bt_all(self._vhat)))
        T_unit = np.zeros((self._T0.size, len(units)))
        dx = self.model.config.dropper_x  # increasing
        xdof = self.model.dof_x
        for j, (i0, i1, z) in enumerate(units):
            a = int(np.searchsorted(dx, xdof[i0], side="left"))
            b = int(np.searchsorted(dx, xdof[i1 - 1], side="right"))
            if b <= a:
                continue
            ci, ti = self._dd[a:b, 0], self._dd[a:b, 1]

            def at(d):
                ok = (d >= i0) & (d < i1)
                return np.where(ok, z[np.clip(d - i0, 0, z.size - 1)], 0.0)
            T_unit[a:b, j] = -k[a:b] * (1 + bR * c_v) * (at(ci) - at(ti))
        return T_base, T_unit

    def unit_response(self, x1: float, x0: float, w1: float, w0: float):
        """K_eff^-1 (w1 N(x1) + w0 N(x0)) on the dofs near x0, x1: (i0, i1, values)."""
        i0, i1 = self._window_range(min(x0, x1), max(x0, x1))
        g = np.zeros(i1 - i0)
        first = i1
        for x, w in ((x1, w1), (x0, w0)):
            if w != 0.0:
                dofs, N = self._element(x)
                ok = dofs >= 0
                np.add.at(g, dofs[ok] - i0, w * N[ok])
                first = min(first, int(dofs[ok].min()))
        return i0, i1, self._lu.local_solve(g, i0, i1, j0=first)

    def _window_range(self, xa: float, xb: float) -> tuple[int, int]:
        dx = self.model.dof_x
        return (int(np.searchsorted(dx, xa - self.window, side="left")),
                int(np.searchsorted(dx, xb + self.window, side="right")))

    def _probe_window(self) -> float:
        """Half-width [m] beyond which K_eff^-1 of a point load on the contact wire is below
        1e-16 of its peak, found from one full solve at mid-line, plus two elements."""
        m = self.model
        xc = m.x_contact
        xm = xc[xc.size // 2]
        f = np.zeros(m.n_dof)
        d = m.contact_dof[xc.size // 2]
        f[d] = 1.0
        z = np.abs(self._lu.solve(f))
        far = np.abs(m.dof_x - xm)[z > 1e-16 * z.max()].max()
        return float(far + 2 * np.diff(xc).max())

    def _check_step(self, h: float) -> None:
        """A step of another size than the last changes the scheme (a new one is factorised
        the first time); one that differs from it by rounding only is the same."""
        if abs(h - self.h) > 1e-12 * self.h:
            self._change_step(h)

    def _predictors_at_rest(self, u: np.ndarray) -> np.ndarray:
        """(ahat, vhat) for which v = a = 0 at displacement u."""
        return np.vstack([u / (self.b_hht * self.h**2), self.g_hht / (self.b_hht * self.h) * u])

    @property
    def vel(self) -> np.ndarray:
        return self.g_hht / (self.b_hht * self.h) * self.u - self._pred[1]

    @property
    def acc(self) -> np.ndarray:
        return self.u / (self.b_hht * self.h**2) - self._pred[0]

    def _base_solve(self, f) -> np.ndarray:
        """u_n+1 of the HHT step K_eff u_n+1 = f + M p + K q (+ the slack droppers' terms) for
        the load term ``f`` (the (1 + alpha) f_n+1 - alpha f_n of the external forces, as
        (dofs, values) of its few nonzero entries, or None), with
        the droppers of the last step's slack set taken out of the t_n terms only; keeps the
        Newmark predictors."""
        n = self.model.n_dof
        X = np.empty((3, n))
        X[0] = self.u
        X[1:] = self._pred
        P = self._C @ X  # ahat', vhat', p - c_m/c_k q, q / c_k
        rhs = self._M @ P[2]
        if f is not None:
            np.add.at(rhs, f[0], f[1])
        # droppers slack at t_n: no stiffness and no static tension in the t_n terms
        Sn = np.flatnonzero(self.slack)
        if Sn.size:
            a = self.a_hht
            Bt_u = self._bt(self.u, Sn)
            Bt_v = self.g_hht / (self.b_hht * self.h) * Bt_u - self._bt(self._pred[1], Sn)
            old_k = a * self.bR * Bt_v + a * Bt_u  # the stiffness terms at t_n, at the droppers
            self._b_add(rhs, Sn, -(self._dk[Sn] * old_k - a * self._T0[Sn]))
        self._new_pred = P[:2]
        self._vhat = P[1]
        u = self._lu.solve(rhs)
        u += P[3]
        return u

    def _settle_slack(self, solve):
        """The set of slack droppers at t_n+1, consistent: every taut dropper pulling and every
        slack one such that it would push if it were attached. The force is the one the slack
        step removes (elastic and stiffness-proportional damping, see dropper_tension), so
        the criterion and the force law agree.
        ``solve(slack)`` gives u_n+1 with that set slack; returns (u_n+1, slack).

        A tension-only dropper is a convex one-sided spring, so this linear complementarity
        problem has one solution. All violations are flipped at once first (one or two trials
        in practice); should that cycle, Murty's least-index rule (flip only the first
        violation) is used, which cannot cycle on such a problem."""
        slack = self.slack.copy()
        seen = []
        murty = False
        c_v = self.g_hht / (self.b_hht * self.h)  # v_n+1 = c_v u_n+1 - vhat
        e_vhat = self._bt_all(self._vhat)
        for _ in range(self.max_slack_iterations + 4 * slack.size):
            u_new = solve(slack)
            e = self._bt_all(u_new)
            T = self._T0 - self._dk * (e + self.bR * (c_v * e - e_vhat))  # elastic + damping
            new_slack = T < -1e-9 * self._T0
            wrong = np.flatnonzero(new_slack != slack)
            if wrong.size == 0:
                return u_new, slack
            if not murty and any(np.array_equal(new_slack, s_) for s_ in seen):
                murty = True
            if murty:
                new_slack = slack.copy()
                new_slack[wrong[0]] = not slack[wrong[0]]
            else:
                seen.append(slack)
            slack = new_slack
        raise StepError(f"the set of slack droppers does not settle at t = {self.time + self.h:.6g} s")

    def _commit(self, u_new: np.ndarray, slack: np.ndarray) -> None:
        self.u, self._pred, self.slack = u_new, self._new_pred, slack

    def _woodbury(self, z: np.ndarray, slack) -> np.ndarray:
        """K_eff^-1 with the droppers in ``slack`` taken out, applied to a vector whose plain
        K_eff^-1 image is ``z`` (the homogeneous part of :meth:`_with_slack`)."""
        S = np.flatnonzero(slack)
        if S.size == 0:
            return z
        k = self._dk[S]
        BtZ = np.array([[self._bt_local(i, j) for j in S] for i in S])  # b_i^T K_eff^-1 b_j
        A = np.eye(S.size) - (self.c_k * k)[:, None] * BtZ
        return self._z_add(z, S, np.linalg.solve(A, self.c_k * k * self._bt(z, S)))

    def _with_slack(self, u0, slack):
        """Solve the step with the droppers in ``slack`` (at t_n+1) taken out: their stiffness
        leaves K_eff (Woodbury on the precomputed local columns K_eff^-1 b_j), and so do their
        stiffness-proportional damping on the predictor and their static tension (which pulled
        the contact wire up and the carrier down), both with the HHT weight (1 + alpha)."""
        S = np.flatnonzero(slack)
        if S.size == 0:
            return u0
        a = self.a_hht
        k = self._dk[S]
        u1 = self._z_add(u0, S, -(1 + a) * (self._T0[S] + self.bR * k * self._bt(self._vhat, S)))
        return self._woodbury(u1, slack)

    # b_j and K_eff^-1 b_j of the droppers, by index (b_j = e_contact - e_carrier; -1: fixed)
    def _bt_all(self, vec: np.ndarray) -> np.ndarray:
        """b^T vec for every dropper: contact-wire minus carrier value (> 0 shortens it)."""
        return self._bt(vec, slice(None))

    def _bt(self, vec: np.ndarray, S) -> np.ndarray:
        """b_j^T vec for the droppers S."""
        ci, ti = self._dd[S, 0], self._dd[S, 1]
        return np.where(ci >= 0, vec[np.maximum(ci, 0)], 0.0) - np.where(ti >= 0, vec[np.maximum(ti, 0)], 0.0)

    def _b_add(self, out: np.ndarray, S, vals) -> None:
        """out += sum_j vals_j b_j, in place."""
        for j, v in zip(S, vals):
            ci, ti = self._dd[j]
            if ci >= 0:
                out[ci] += v
            if ti >= 0:
                out[ti] -= v

    def _bt_local(self, i: int, j: int) -> float:
        """b_i^T K_eff^-1 b_j from the stored window of column j."""
        i0, i1, z = self._Zloc[j]
        return sum(sgn * float(z[d - i0]) for d, sgn in ((self._dd[i, 0], 1.0), (self._dd[i, 1], -1.0))
                   if d >= 0 and i0 <= d < i1)

    def _z_add(self, vec: np.ndarray, S, coef) -> np.ndarray:
        """vec + sum_j coef_j K_eff^-1 b_j (a new array)."""
        out = vec.copy()
        for j, c in zip(S, coef):
            i0, i1, z = self._Zloc[j]
            out[i0:i1] += c * z
        return out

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
