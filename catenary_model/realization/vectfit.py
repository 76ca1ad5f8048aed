"""Rational approximation of frequency responses by relaxed vector fitting.

Gustavsen & Semlyen (1999), with the relaxed pole identification of Gustavsen (2006). The
fitted model of a real system is

    f(s) = d + sum_real r_j / (s - a_j) + sum_pairs [ r_j / (s - a_j) + conj(r_j) / (s - conj(a_j)) ]

with stable poles (Re a < 0). Only one pole of each complex pair is stored (Im a > 0).
Used to realise the moving-frame receptances of ASM2 in the time domain.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RationalModel", "vector_fit"]


@dataclass(frozen=True)
class RationalModel:
    """Pole-residue model ``f(s) = d + sum_j w_j-weighted terms`` of a real system.

    Attributes
    ----------
    poles : ndarray, complex
        Real poles and the upper member of each complex pair [rad/s].
    residues : ndarray, complex
        Residues, real for real poles.
    d : float
        Direct term.
    """

    poles: np.ndarray
    residues: np.ndarray
    d: float

    @property
    def is_pair(self) -> np.ndarray:
        return self.poles.imag != 0.0

    @property
    def output_weights(self) -> np.ndarray:
        """2 for a stored complex pole (its conjugate is implied), 1 for a real pole."""
        return np.where(self.is_pair, 2.0, 1.0)

    def __call__(self, s) -> np.ndarray:
        s = np.asarray(s, dtype=complex)[..., None]
        a, r = self.poles, self.residues
        terms = r / (s - a) + np.where(self.is_pair, np.conj(r) / (s - np.conj(a)), 0.0)
        return self.d + terms.sum(axis=-1)


def _basis(s: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """Real-coefficient basis columns: one per real pole, two per complex pair."""
    cols = []
    for a in poles:
        if a.imag == 0.0:
            cols.append(1.0 / (s - a.real))
        else:
            p, q = 1.0 / (s - a), 1.0 / (s - np.conj(a))
            cols.append(p + q)
            cols.append(1j * p - 1j * q)
    return np.array(cols).T


def _real_state_matrix(poles: np.ndarray):
    """(A, b) of a real state-space whose transfer functions are the basis columns."""
    n = sum(1 if a.imag == 0 else 2 for a in poles)
    A = np.zeros((n, n))
    b = np.zeros(n)
    k = 0
    for a in poles:
        if a.imag == 0.0:
            A[k, k], b[k] = a.real, 1.0
            k += 1
        else:
            A[k:k + 2, k:k + 2] = [[a.real, a.imag], [-a.imag, a.real]]
            b[k] = 2.0
            k += 2
    return A, b


def _coeffs_to_residues(x: np.ndarray, poles: np.ndarray) -> np.ndarray:
    res, k = [], 0
    for a in poles:
        if a.imag == 0.0:
            res.append(complex(x[k]))
            k += 1
        else:
            res.append(complex(x[k], x[k + 1]))
            k += 2
    return np.array(res, dtype=complex)


def _stack(A: np.ndarray, b: np.ndarray | None = None):
    Ar = np.vstack([A.real, A.imag])
    return Ar if b is None else (Ar, np.concatenate([b.real, b.imag]))


def vector_fit(s, f, n_pairs: int, weight=None, n_iter: int = 12,
               f_lo_hz: float | None = None, f_hi_hz: float | None = None,
               direct: bool = True) -> RationalModel:
    """Fit a stable rational model with ``n_pairs`` complex pole pairs to samples f(s), s = i Omega.

    Parameters
    ----------
    s : array_like, complex
        Sample points on the imaginary axis, s = i Omega with Omega >= 0 [rad/s].
    f : array_like, complex
        Frequency response at ``s``.
    weight : array_like or None
        Least-squares weights (e.g. 1/|f| for relative accuracy).
    f_lo_hz, f_hi_hz : float or None
        Range over which the starting poles are spread (default: the sample range).
    direct : bool
        Fit a direct term d; ``False`` gives a strictly proper model (d = 0).
    """
    s = np.asarray(s, dtype=complex)
    f = np.asarray(f, dtype=complex)
    w = np.ones(s.size) if weight is None else np.asarray(weight, dtype=float)
    om = s.imag
    lo = 2 * np.pi * f_lo_hz if f_lo_hz else max(om[om > 0].min(), 1e-3)
    hi = 2 * np.pi * f_hi_hz if f_hi_hz else om.max()
    beta = np.geomspace(lo, hi, n_pairs)
    poles = -0.01 * beta + 1j * beta
    ones = np.ones((s.size, 1))
    d_col = ones if direct else np.zeros((s.size, 0))
    for _ in range(n_iter):
        Phi = _basis(s, poles)
        n = Phi.shape[1]
        nd = n + d_col.shape[1]
        A = np.hstack([Phi, d_col, -(np.hstack([Phi, ones]) * f[:, None])]) * w[:, None]
        Ar = _stack(A)
        # relaxation: the real part of sum(sigma) equals the number of samples (non-trivial solution)
        row = np.zeros(Ar.shape[1])
        row[nd:] = np.hstack([Phi, ones]).sum(axis=0).real
        scale = np.linalg.norm(w * f) / s.size
        Ar = np.vstack([Ar, scale * row])
        br = np.zeros(Ar.shape[0])
        br[-1] = scale * s.size
        col_norm = np.linalg.norm(Ar, axis=0)
        col_norm[col_norm == 0] = 1.0
        x = np.linalg.lstsq(Ar / col_norm, br, rcond=None)[0] / col_norm
        c, dt = x[nd:nd + n], x[-1]
        if abs(dt) < 1e-8:
            dt = 1e-8 if dt >= 0 else -1e-8
        Am, bm = _real_state_matrix(poles)
        z = np.linalg.eigvals(Am - np.outer(bm, c) / dt)
        z = np.where(z.real > 0, -z.real + 1j * z.imag, z)  # flip unstable poles
        real = z[np.abs(z.imag) <= 1e-10 * np.abs(z)].real
        upper = z[z.imag > 1e-10 * np.abs(z)]
        poles = np.concatenate([real.astype(complex), upper])
    Phi = _basis(s, poles)
    A = np.hstack([Phi, d_col]) * w[:, None]
    Ar, br = _stack(A, w * f)
    col_norm = np.linalg.norm(Ar, axis=0)
    col_norm[col_norm == 0] = 1.0
    x = np.linalg.lstsq(Ar / col_norm, br, rcond=None)[0] / col_norm
    n = Phi.shape[1]
    d = float(x[n]) if direct else 0.0
    return RationalModel(poles=poles, residues=_coeffs_to_residues(x[:n], poles), d=d)
