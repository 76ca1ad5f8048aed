"""HHT-alpha time integration of the FE catenary with slackening droppers (issue 4, point 4).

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
"""
from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from pantograph_model.stepping import StepError, TimeStepper

from ._checks import ParameterError, require_positive
from .fe_model import FEModel

__all__ = ["HHT_PAPER", "FEDynamics"]


class _BandedSPD:
    """Cholesky factor of a symmetric positive definite matrix with a narrow band (the FE
    dofs are ordered along the line): one banded triangular solve pair per step."""

    def __init__(self, A):
        from scipy.linalg import cholesky_banded
        A = A.tocoo()
        low = A.row >= A.col
        bw = int(np.max(A.row[low] - A.col[low]))
        ab = np.zeros((bw + 1, A.shape[0]))
        ab[A.row[low] - A.col[low], A.col[low]] += A.data[low]
        self.bw = bw
        self._cb = np.asfortranarray(cholesky_banded(ab, lower=True))
        from scipy.linalg.lapack import dpbtrs
        self._dpbtrs = dpbtrs

    def solve(self, b):
        x, info = self._dpbtrs(self._cb, b, lower=1)
        if info != 0:
            raise StepError(f"banded solve failed (LAPACK info {info})")
        return x

#: The paper's HHT constants (Appendix A).
HHT_PAPER = {"alpha": -0.05, "beta": 0.2756, "gamma": 0.55}


def _hermite(s: float, l: float) -> np.ndarray:
    """Hermite shape functions (w1, w1', w2, w2') at s in [0, 1] of an element of length l."""
    return np.array([2 * s**3 - 3 * s**2 + 1, l * (s**3 - 2 * s**2 + s), -2 * s**3 + 3 * s**2, l * (s**3 - s**2)])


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
        Time step [s] (fixed: K_eff is factorised for it).
    v : float
        Speed [m/s].
    x0 : float
        Position of the trailing (or only) contact point at t = 0 [m].
    offsets : sequence of float
        Offsets of the contact points from it [m] (e.g. (L, 0) for a leading and a trailing one).
    initial_forces : sequence of float
        Contact forces [N] the line is in static equilibrium with at t = 0.
    """

    _state_attrs = ("u", "vel", "acc", "slack")
    _mutable_state = ()

    def __init__(self, model: FEModel, h: float = 1e-3, v: float = 0.0, x0: float = 0.0,
                 offsets=(0.0,), initial_forces=None, hht: dict | None = None,
                 max_slack_iterations: int = 20, hold: str = "foh") -> None:
        n = len(offsets)
        self.input_names = tuple(f"F_contact_{i + 1}" for i in range(n))
        self.output_names = tuple(f"w_{i + 1}" for i in range(n))
        super().__init__(hold="foh" if hold == "quadratic" else hold)
        self.model = model
        self.h = require_positive("h", h)
        self.v, self.x0 = float(v), float(x0)
        self.offsets = np.asarray(offsets, dtype=float)
        c = {**HHT_PAPER, **(hht or {})}
        self.a_hht, self.b_hht, self.g_hht = c["alpha"], c["beta"], c["gamma"]
        if not -1 / 3 <= self.a_hht <= 0:
            raise ParameterError(f"parameter 'alpha' (HHT) must be in [-1/3, 0] (got {self.a_hht:g})")
        self.max_slack_iterations = max_slack_iterations
        d = model.design.damping
        self.aR, self.bR = d.alpha, d.beta
        M, K = model.M, model.K
        dt, a, b, g = self.h, self.a_hht, self.b_hht, self.g_hht
        self.c_m = 1 / (b * dt**2) + (1 + a) * g / (b * dt) * self.aR
        self.c_k = (1 + a) + (1 + a) * g / (b * dt) * self.bR
        self._lu = _BandedSPD(self.c_m * M + self.c_k * K)
        # droppers: b_j = e_contact - e_carrier; K holds k_j b_j b_j^T; slack removes it
        dd = model.dropper_dofs
        self._dk = model.dropper_k
        self._T0 = model.config.dropper_tension
        B = np.zeros((model.n_dof, dd.shape[0]))
        for j, (ci, ti) in enumerate(dd):
            if ci >= 0:
                B[ci, j] += 1.0
            if ti >= 0:
                B[ti, j] -= 1.0
        self._dd = dd
        self._Z = self._lu.solve(B)  # K_eff^-1 b_j for every dropper
        self._B = B
        # state: static equilibrium under the initial forces at the start positions
        F0 = np.zeros(n) if initial_forces is None else np.asarray(initial_forces, dtype=float)[:n]
        self._inputs = F0.copy()
        self._prev_inputs = F0.copy()
        self._prev2_inputs = F0.copy()
        f = self._load(0.0, F0)
        self.u = spla.spsolve(K.tocsc(), f)
        self.vel = np.zeros(model.n_dof)
        self.acc = np.zeros(model.n_dof)
        self.slack = np.zeros(dd.shape[0], dtype=bool)
        if np.any(self.dropper_tension() < 0):
            raise StepError("the initial forces put droppers in compression: start from a smaller force")

    # -- geometry of the moving loads -------------------------------------------------------------
    def positions(self, t: float) -> np.ndarray:
        return self.x0 + self.offsets + self.v * t

    def _element(self, x: float):
        xc = self.model.x_contact
        if not xc[0] <= x <= xc[-1]:
            raise StepError(f"contact point at x = {x:.3f} m has left the line [{xc[0]:g}, {xc[-1]:g}] m")
        e = int(min(np.searchsorted(xc, x, side="right") - 1, xc.size - 2))
        l = xc[e + 1] - xc[e]
        N = _hermite((x - xc[e]) / l, l)
        rl, rr = self.model.contact_rot_dof[e]
        dofs = np.array([self.model.contact_dof[e], rl, self.model.contact_dof[e + 1], rr])
        return dofs, N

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
    def _bt(self, vec: np.ndarray, j: int) -> float:
        ci, ti = self._dd[j]
        return (vec[ci] if ci >= 0 else 0.0) - (vec[ti] if ti >= 0 else 0.0)

    def _elongation(self, u: np.ndarray) -> np.ndarray:
        """b^T u for every dropper: contact-wire minus carrier displacement (> 0 shortens it)."""
        ci, ti = self._dd[:, 0], self._dd[:, 1]
        uc = np.where(ci >= 0, u[np.maximum(ci, 0)], 0.0)
        ut = np.where(ti >= 0, u[np.maximum(ti, 0)], 0.0)
        return uc - ut

    def dropper_tension(self, u: np.ndarray | None = None, slack=None) -> np.ndarray:
        """Tension of every dropper [N] (0 when slack)."""
        u = self.u if u is None else u
        T = self._T0 - self._dk * self._elongation(u)
        return np.where(self.slack if slack is None else slack, 0.0, T)

    # -- the step ---------------------------------------------------------------------------------
    def _step_impl(self, h: float) -> None:
        self._check_step(h)
        F_new = self._inputs
        F_old = self._inputs if self.hold == "zoh" else self._prev_inputs  # held, or ramped
        a = self.a_hht
        f = (1 + a) * self._load(self.time + self.h, F_new) - a * self._load(self.time, F_old)
        rhs = self._rhs(f)
        u0 = self._lu.solve(rhs)
        u_new, slack = self._settle_slack(lambda s: self._with_slack(u0, rhs, s))
        self._commit(u_new, slack)

    def _check_step(self, h: float) -> None:
        if abs(h - self.h) > 1e-12 * self.h:
            raise ParameterError(f"the FE catenary was factorised for steps of {self.h:g} s (got {h:g} s)")

    def _rhs(self, f: np.ndarray) -> np.ndarray:
        """Right-hand side of the HHT step K_eff u_n+1 = rhs for the load term ``f`` (the
        (1 + alpha) f_n+1 - alpha f_n of the external forces); keeps the Newmark predictors."""
        dt, a, b, g = self.h, self.a_hht, self.b_hht, self.g_hht
        M, K = self.model.M, self.model.K
        u, v, acc = self.u, self.vel, self.acc
        ahat = (u + dt * v) / (b * dt**2) + (0.5 - b) / b * acc
        vhat = g / (b * dt) * (u + dt * v) + g * dt * (0.5 - b) / b * acc - v - dt * (1 - g) * acc
        rhs_m = ahat + (1 + a) * self.aR * vhat + a * self.aR * v
        old_k = a * self.bR * v + a * u  # the stiffness terms at t_n
        rhs = f + M @ rhs_m + K @ ((1 + a) * self.bR * vhat + old_k)
        # droppers slack at t_n: no stiffness and no static tension in the t_n terms
        Sn = np.flatnonzero(self.slack)
        if Sn.size:
            Bn = self._B[:, Sn]
            rhs -= Bn @ (self._dk[Sn] * (Bn.T @ old_k)) - a * (Bn @ self._T0[Sn])
        self._ahat, self._vhat = ahat, vhat
        return rhs

    def _settle_slack(self, solve):
        """Iterate the set of slack droppers to consistency: ``solve(slack)`` gives u_n+1 with
        that set slack; returns (u_n+1, slack)."""
        slack = self.slack.copy()
        seen = []
        for _ in range(self.max_slack_iterations):
            u_new = solve(slack)
            T = self._T0 - self._dk * self._elongation(u_new)
            new_slack = T < -1e-9 * self._T0
            if np.array_equal(new_slack, slack):
                return u_new, slack
            if any(np.array_equal(new_slack, s_) for s_ in seen):
                # the active set cycles (a dropper on the edge of slackening): slacken the union
                # of the cycle, which leaves no dropper in compression
                slack = np.logical_or.reduce(seen + [new_slack])
                return solve(slack), slack
            seen.append(slack)
            slack = new_slack
        raise StepError(f"the set of slack droppers does not settle at t = {self.time + self.h:.6g} s")

    def _commit(self, u_new: np.ndarray, slack: np.ndarray) -> None:
        dt, b, g = self.h, self.b_hht, self.g_hht
        self.acc = u_new / (b * dt**2) - self._ahat
        self.vel = g / (b * dt) * u_new - self._vhat
        self.u, self.slack = u_new, slack

    def _woodbury(self, z: np.ndarray, slack) -> np.ndarray:
        """K_eff^-1 with the droppers in ``slack`` taken out, applied to a vector whose plain
        K_eff^-1 image is ``z`` (the homogeneous part of :meth:`_with_slack`)."""
        S = np.flatnonzero(slack)
        if S.size == 0:
            return z
        Z, k, BS = self._Z[:, S], self._dk[S], self._B[:, S]
        A = np.eye(S.size) - (self.c_k * k)[:, None] * (BS.T @ Z)
        return z + Z @ np.linalg.solve(A, self.c_k * k * (BS.T @ z))

    def _with_slack(self, u0, rhs, slack):
        """Solve the step with the droppers in ``slack`` (at t_n+1) taken out: their stiffness
        leaves K_eff (Woodbury on the precomputed columns K_eff^-1 b_j), and so do their
        stiffness-proportional damping on the predictor and their static tension (which pulled
        the contact wire up and the carrier down), both with the HHT weight (1 + alpha)."""
        S = np.flatnonzero(slack)
        if S.size == 0:
            return u0
        a = self.a_hht
        k, BS = self._dk[S], self._B[:, S]
        u1 = u0 - self._Z[:, S] @ ((1 + a) * (self._T0[S] + self.bR * k * (BS.T @ self._vhat)))
        return self._woodbury(u1, slack)

    def outputs(self) -> np.ndarray:
        return self.wire_displacement()

    def support_uplift(self) -> np.ndarray:
        """Current vertical displacement of the contact wire at every support [m]."""
        xc = self.model.x_contact
        idx = np.searchsorted(xc, self.model.config.support_x)
        dofs = self.model.contact_dof[np.clip(idx, 0, xc.size - 1)]
        return np.where(dofs >= 0, self.u[np.maximum(dofs, 0)], 0.0)
