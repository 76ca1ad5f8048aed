"""Wavelength of the standing-load response at v = 0 and the fit of mu (paper Eqs. 33-36, Sec. 4.2)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from pcosim_base import ParameterError
from .dispersion import StringParameters, dispersion_coefficients

__all__ = ["wavelength_v0", "fit_density"]


def wavelength_v0(omega, params: StringParameters) -> np.ndarray:
    """lambda_Omega = 2 pi / |Re kappa|, kappa = sqrt(-sig/eta), for a harmonic load at rest [m] (Eqs. 33-36).

    Vectorised over ``omega`` [rad/s] (> 0).
    """
    omega = np.asarray(omega, dtype=float)
    _, eta, _, sig = dispersion_coefficients(omega, 0.0, params)
    kappa = np.sqrt(-sig / eta)
    return 2.0 * np.pi / np.abs(kappa.real)


def fit_density(omega, wavelengths, params: StringParameters, mu0: float | None = None):
    """Least-squares mu [kg/m] such that ASM2's lambda_Omega matches measured wavelengths (Sec. 4.2).

    Parameters
    ----------
    omega : array_like
        Angular frequencies [rad/s] of the data.
    wavelengths : array_like
        Dominant wavelengths [m] measured at those frequencies (e.g. from the FE model).
    params : ASM1Parameters or ASM2Parameters
        Model whose other values (T, k, damping) are kept.

    Returns
    -------
    mu : float
        Fitted linear density [kg/m].
    rms : float
        Root-mean-square wavelength residual at the fit [m].
    """
    omega = np.asarray(omega, dtype=float).ravel()
    lam = np.asarray(wavelengths, dtype=float).ravel()
    if omega.size != lam.size or omega.size == 0:
        raise ParameterError(f"fit_density needs equal, non-empty arrays of frequencies and "
                             f"wavelengths (got {omega.size} and {lam.size})")
    if np.any(lam <= 0) or np.any(omega <= 0):
        raise ParameterError("fit_density: frequencies and wavelengths must be > 0")
    # Undamped, lambda = 2 pi sqrt(T/(mu Omega^2 - k)): a good start.
    if mu0 is None:
        mu0 = float(np.median((params.T * (2 * np.pi / lam) ** 2 + params.k) / omega**2))

    def resid(x):
        return wavelength_v0(omega, replace(params, mu=float(x[0]))) - lam

    from scipy.optimize import least_squares  # a heavy import, needed only here

    sol = least_squares(resid, x0=[mu0], bounds=([1e-9], [np.inf]), x_scale=[mu0],
                        xtol=1e-14, ftol=1e-14, gtol=1e-14)
    return float(sol.x[0]), float(np.sqrt(np.mean(sol.fun**2)))
