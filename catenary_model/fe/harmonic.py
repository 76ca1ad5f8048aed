"""Harmonic analyses of the FE catenary at v = 0 (paper Eqs. 37-40, Sec. 4.2).

u = (-Omega^2 M + i Omega C + K)^-1 F for a unit force on the contact wire (Eq. 37); the
contact-wire field w(x) at t = 0 along one side of the load; its dominant wavelength by the
DFT with a window of M whole cycles of each trial wavelength (Eqs. 38-40, M = 7).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from .assembly import FEModel
from .elements import hermite

__all__ = ["harmonic_response", "contact_field", "windowed_dft", "dominant_wavelength"]


def harmonic_response(model: FEModel, x_load: float, omega: float) -> np.ndarray:
    """Complex dof amplitudes under a unit harmonic force at the contact-wire node x_load (Eq. 37)."""
    d = model.design.damping
    C = d.alpha * model.M + d.beta * model.K
    A = (-(omega**2) * model.M + 1j * omega * C + model.K).tocsc()
    i = int(np.argmin(np.abs(model.x_contact - x_load)))
    f = np.zeros(model.n_dof, dtype=complex)
    f[model.contact_dof[i]] = 1.0
    return spla.spsolve(A, f)


def contact_field(model: FEModel, u: np.ndarray, x) -> np.ndarray:
    """The contact wire's displacement at positions x from the dof values u (Hermite shapes)."""
    xc = model.x_contact
    x = np.asarray(x, dtype=float)
    e = np.clip(np.searchsorted(xc, x, side="right") - 1, 0, xc.size - 2)
    l = xc[e + 1] - xc[e]
    N = np.stack(hermite((x - xc[e]) / l, l))
    dofs = np.stack([model.contact_dof[e], model.contact_rot_dof[e, 0], model.contact_dof[e + 1],
                     model.contact_rot_dof[e, 1]])
    vals = np.where(dofs >= 0, u[np.maximum(dofs, 0)], 0.0)
    return np.sum(N * vals, axis=0)


def windowed_dft(w: np.ndarray, dx: float, lam, M: int = 7) -> np.ndarray:
    """W_lambda = (2/N) |sum_{n=1..N} w(n) exp(-2 pi i n M / N)|, N = M lambda / dx (Eqs. 38-40)."""
    lam = np.atleast_1d(np.asarray(lam, dtype=float))
    out = np.empty(lam.size)
    for j, L in enumerate(lam):
        N = int(round(M * L / dx))
        if N < 2 or N > w.size:
            out[j] = np.nan
            continue
        n = np.arange(1, N + 1)
        out[j] = 2.0 / N * abs(np.sum(w[:N] * np.exp(-2j * np.pi * n * M / N)))
    return out


def dominant_wavelength(model: FEModel, omega: float, x_load: float | None = None, M: int = 7,
                        lam=None, dx: float = 0.05):
    """The wavelength with the largest W_lambda for a force at omega [rad/s] at x_load
    (default: mid-span of the middle span), sampled behind the load from it. Returns
    (lambda [m], lambdas, W_lambda)."""
    sx = model.config.support_x
    if x_load is None:
        x_load = sx[model.config.span_index] + model.design.span_length / 2
    u = harmonic_response(model, x_load, omega)
    lam = np.linspace(3.0, 60.0, 2281) if lam is None else np.asarray(lam, dtype=float)
    n_max = int(np.ceil(M * lam.max() / dx)) + 1
    x = x_load + dx * np.arange(1, n_max + 1)
    x = x[x < sx[-1]]
    w = contact_field(model, u, x).real  # at t = 0 (Eq. 38)
    W = windowed_dft(w, dx, lam, M)
    return float(lam[np.nanargmax(W)]), lam, W
