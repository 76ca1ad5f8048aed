"""The HHT-alpha scheme of the FE catenary's stepper for a step size, and its solves.

    M a + C v + K u = F(t),   C = alpha_R M + beta_R K   (the paper's Eq. 1)

is stepped about the static configuration by the HHT-alpha method (paper: alpha = -0.05,
beta = (1 - alpha)^2 / 4, gamma = 1/2 - alpha; the constants and weights of :mod:`.hht`). The
effective matrix K_eff = M / (beta dt^2) + (1 + alpha) gamma / (beta dt) C + (1 + alpha) K is
factorised once per step size (:class:`~.banded.BandedCholesky`). K_eff^-1 of a point load
decays within a few elements, so the responses to the contact loads and to the droppers are
solved on windows of dofs around them. The state is u and the Newmark predictors
(ahat, vhat), from which the velocities and accelerations follow.
"""
from __future__ import annotations

import numpy as np

from .banded import BandedCholesky
from .hht import effective_weights, predictor_matrix

__all__ = ["HHTScheme"]


class HHTScheme:
    """The schemes of the step sizes used, the state's velocities and accelerations, and the
    step's solves with the current scheme's factor.

    A mixin of :class:`~.dynamics.FEDynamics`: it reads ``model``, the HHT constants
    ``a_hht``, ``b_hht``, ``g_hht``, the Rayleigh damping ``aR``, ``bR``, the mass matrix
    ``_M``, the droppers' dofs ``_dd``, stiffnesses ``_dk`` and static tensions ``_T0``, the
    state ``u``, ``_pred``, ``slack`` and the cache ``_schemes`` (a dict), and calls
    ``_element`` (:class:`~.moving_loads.MovingLoads`), ``_bt`` and ``_b_add``
    (:class:`~.slack_droppers.SlackDroppers`). It sets ``h``, ``c_m``, ``c_k``, ``_lu``,
    ``_C``, ``window`` and ``_Zloc`` (the scheme), and ``_new_pred``, ``_vhat`` (the step's
    predictors).
    """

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
