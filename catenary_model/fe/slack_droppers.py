"""The droppers of the FE catenary's HHT step, which go slack rather than push.

Dropper j joins a contact-wire dof and a carrier dof (-1 where fixed):
b_j = e_contact - e_carrier, and K holds k_j b_j b_j^T. A dropper whose static tension would
be overcome goes slack: its stiffness is taken out of the step exactly by a low-rank
(Woodbury) correction with the precomputed K_eff^-1 b_j (local windows), and the set of slack
droppers is iterated within the step until it is consistent, so no dropper ever carries
compression. :class:`SlackDroppers` holds the droppers' forces, that iteration, the
correction and the products with the b_j.
"""
from __future__ import annotations

import numpy as np

from pcosim_base.stepping import StepError

__all__ = ["SlackDroppers"]


class SlackDroppers:
    """The droppers' forces and the slack droppers of a step.

    A mixin of :class:`~.dynamics.FEDynamics`: it reads the droppers' dofs ``_dd`` (pairs
    contact, carrier), stiffnesses ``_dk`` and static tensions ``_T0``, ``model``, the HHT
    constants ``a_hht``, ``b_hht``, ``g_hht``, ``bR``, the scheme's ``h``, ``c_k`` and
    ``_Zloc`` (:class:`~.hht_scheme.HHTScheme`), the step's ``_vhat``, the state ``u``,
    ``_pred``, ``slack``, ``vel``, ``time`` and ``max_slack_iterations``.
    """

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

    @property
    def n_droppers(self) -> int:
        return int(self._T0.size)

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
