"""Matrices, statics and receptance of a lumped pantograph chain (paper Eq. 18).

Degrees of freedom are the upward displacements of the masses, head first, from the
unloaded position. The contact force ``F`` (> 0 pushes the pantograph down) acts on the head
through the penalty spring ``k_h``.
"""
from __future__ import annotations

import numpy as np

from .parameters import PantographParameters

__all__ = ["LumpedPantograph"]


def _chain_matrix(values: np.ndarray) -> np.ndarray:
    """Tridiagonal matrix of a chain whose element i joins dof i to dof i+1 (last: to ground)."""
    n = values.size
    mat = np.diag(values.copy())
    mat[1:, 1:] += np.diag(values[:-1])
    off = -values[:-1]
    mat[np.arange(n - 1), np.arange(1, n)] = off
    mat[np.arange(1, n), np.arange(n - 1)] = off
    return mat


class LumpedPantograph:
    """A lumped pantograph model built from :class:`PantographParameters`.

    Attributes
    ----------
    M, C, K : ndarray, shape (n, n)
        Mass [kg], damping [N s/m] and stiffness [N/m] matrices, head first.
    uplift : ndarray, shape (n,)
        Load vector of the static uplift (unit on the lowest mass).
    head : ndarray, shape (n,)
        Selector of the head degree of freedom (unit on the first mass).
    """

    def __init__(self, params: PantographParameters | None = None) -> None:
        self.params = params if params is not None else PantographParameters()
        p = self.params
        self.M = np.diag(np.asarray(p.m, float))
        self.C = _chain_matrix(np.asarray(p.c, float))
        self.K = _chain_matrix(np.asarray(p.k, float))
        n = p.n_masses
        self.uplift = np.zeros(n)
        self.uplift[-1] = 1.0
        self.head = np.zeros(n)
        self.head[0] = 1.0

    @property
    def n(self) -> int:
        return self.params.n_masses

    def dynamic_stiffness(self, omega) -> np.ndarray:
        """-Omega^2 M + i Omega C + K for each omega, shape omega.shape + (n, n)."""
        w = np.asarray(omega, dtype=float)[..., None, None]
        return -(w**2) * self.M + 1j * w * self.C + self.K

    def receptance(self, omega) -> np.ndarray:
        """Hp(Omega) = 1/k_h + [(-Omega^2 M + i Omega C + K)^-1]_(head,head) [m/N] (Eq. 18).

        Vectorised over ``omega`` [rad/s]; a real system, so Hp(-Omega) = conj Hp(Omega).
        """
        omega = np.asarray(omega, dtype=float)
        rhs = np.broadcast_to(self.head.astype(complex), omega.shape + (self.n,))
        x = np.linalg.solve(self.dynamic_stiffness(omega), rhs[..., None])[..., 0]
        return 1.0 / self.params.k_h + x[..., 0]

    __call__ = receptance

    def static_displacement(self, contact_force: float, uplift_force: float) -> np.ndarray:
        """Static displacements of the masses under an uplift and a contact force [m].

        Requires a restrained chain (the last spring > 0).
        """
        f = uplift_force * self.uplift - contact_force * self.head
        return np.linalg.solve(self.K, f)

    def static_head_flexibility(self) -> float:
        """Hp(0) = 1/k_h + [K^-1]_(head,head) [m/N]."""
        return float(self.receptance(0.0).real)

    def state_space(self):
        """First-order form x' = A x + B u with x = (q, q'), u = (uplift, contact force).

        Returns ``(A, B)``.
        """
        n = self.n
        Minv = np.diag(1.0 / np.diag(self.M))
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -Minv @ self.K
        A[n:, n:] = -Minv @ self.C
        B = np.zeros((2 * n, 2))
        B[n:, 0] = Minv @ self.uplift
        B[n:, 1] = -Minv @ self.head
        return A, B
