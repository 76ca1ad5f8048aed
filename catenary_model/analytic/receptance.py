"""Moving-frame displacement field and receptances of the string models (Eqs. 4, 12, 14-17).

All functions broadcast over ``omega`` [rad/s] and ``v`` [m/s]; displacements are per unit
force [m/N]. Point 1 is the leading point at ``x = v t + L``, point 2 the trailing one at
``x = v t``.
"""
from __future__ import annotations

import numpy as np

from pcosim_base import ParameterError
from .dispersion import Poles, StringParameters, poles

__all__ = ["residue_sum", "displacement", "H11", "H12", "H21", "receptances"]


def residue_sum(p: Poles, xi) -> np.ndarray:
    """W(xi)/F by residues (Eq. 12), xi broadcast against the pole arrays' leading shape."""
    xi = np.asarray(xi, dtype=float)[..., None]
    kap = np.where(np.isfinite(p.kappa), p.kappa, 0.0)
    ahead = xi >= 0.0
    use = np.where(ahead, p.below, p.above)
    # Only the decaying exponentials are evaluated; the others are masked before exp().
    arg = np.where(use, -1j * kap * xi, 0.0)
    dD = np.where(use, p.dD, 1.0)
    terms = np.where(use, np.exp(arg) / dD, 0.0)
    sign = np.where(ahead[..., 0], -1j, 1j)
    return sign * terms.sum(axis=-1)


def displacement(xi, omega, v, params: StringParameters) -> np.ndarray:
    """Steady complex amplitude W(xi)/F of the string under a moving harmonic load (Eq. 12).

    ``W(xi) = -i F sum_{Im k<0} exp(-i k xi)/D'(k)`` for xi >= 0 (ahead of the load) and
    ``W(xi) = +i F sum_{Im k>0} exp(-i k xi)/D'(k)`` for xi <= 0 (behind it).
    For ASM1 parameters this is Eq. 4.

    Parameters
    ----------
    xi : array_like
        Moving coordinate x - v t [m], relative to the load.
    omega, v : array_like
        Load frequency [rad/s] and speed [m/s], broadcast with ``xi``.
    """
    # roots once per (omega, v); xi broadcasts against their shape
    return residue_sum(poles(omega, v, params), xi)


def H11(omega, v, params: StringParameters) -> np.ndarray:
    """Direct receptance under the load, H11 = H22 = W(0)/F [m/N] (Eq. 17)."""
    return residue_sum(poles(omega, v, params), 0.0)


def _check_separation(L) -> np.ndarray:
    L = np.asarray(L, dtype=float)
    if np.any(~np.isfinite(L)) or np.any(L < 0):
        bad = L[~np.isfinite(L) | (L < 0)].flat[0]
        raise ParameterError(f"parameter 'L' (separation) must be >= 0 m (got {bad:g})")
    return L


def H12(omega, v, L, params: StringParameters) -> np.ndarray:
    """Displacement at the leading point 1 (xi = +L) per unit force at point 2 [m/N] (Eq. 15)."""
    L = _check_separation(L)
    omega, v, L = np.broadcast_arrays(np.asarray(omega, float), np.asarray(v, float), L)
    return residue_sum(poles(omega, v, params), L)


def H21(omega, v, L, params: StringParameters) -> np.ndarray:
    """Displacement at the trailing point 2 (xi = -L) per unit force at point 1 [m/N] (Eq. 16)."""
    L = _check_separation(L)
    omega, v, L = np.broadcast_arrays(np.asarray(omega, float), np.asarray(v, float), L)
    return residue_sum(poles(omega, v, params), -L)


def receptances(omega, v, L, params: StringParameters):
    """(H11, H12, H21) from one root computation (Eqs. 15-17), broadcast over omega, v, L."""
    L = _check_separation(L)
    omega, v, L = np.broadcast_arrays(np.asarray(omega, float), np.asarray(v, float), L)
    p = poles(omega, v, params)
    return residue_sum(p, 0.0), residue_sum(p, L), residue_sum(p, -L)
