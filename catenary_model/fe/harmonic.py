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


#: windowed_dft's block length: the sums run as blocks of this many samples, each the
#: product of a table of B phase factors with the block (one matrix product for all blocks and
#: wavelengths), times the phase at the block's start
_DFT_BLOCK = 64


def windowed_dft(w: np.ndarray, dx: float, lam, M: int = 7) -> np.ndarray:
    """W_lambda = (2/N) |sum_{n=1..N} w(n) exp(-2 pi i n M / N)|, N = M lambda / dx (Eqs. 38-40).

    With z = exp(-2 pi i M / N) and n = b B + m + 1 (blocks of B = _DFT_BLOCK samples), the sum
    is sum_b z^(b B) sum_m w(b B + m + 1) z^(m + 1): the inner sums of all whole blocks of all
    wavelengths are one matrix product, the last partial block of each is added apart. Every
    phase factor is an exponential of its own angle (none is a power of another), so the
    rounding is that of the direct sum."""
    lam = np.atleast_1d(np.asarray(lam, dtype=float))
    w = np.asarray(w, dtype=float)
    out = np.full(lam.size, np.nan)
    N = np.rint(M * lam / dx).astype(np.int64)
    ok = (N >= 2) & (N <= w.size)
    if not np.any(ok):
        return out
    Nk = N[ok]
    B = _DFT_BLOCK
    theta = -2.0 * np.pi * M / Nk  # the phase step of each wavelength
    n_blocks = int(Nk.max()) // B + 1
    W = np.zeros(n_blocks * B)
    W[:min(w.size, W.size)] = w[:W.size]
    W = W.reshape(n_blocks, B)
    m = np.arange(B)
    Z = np.exp(1j * np.outer(theta, m + 1))  # z^(m + 1)
    start = np.exp(1j * np.outer(theta, B * np.arange(n_blocks)))  # z^(b B)
    q, r = Nk // B, Nk % B  # whole blocks, samples in the last one
    inner = Z @ W.T  # (wavelengths, blocks)
    whole = np.arange(n_blocks)[None, :] < q[:, None]
    total = np.sum(np.where(whole, start * inner, 0.0), axis=1)
    rows = np.arange(Nk.size)
    part = W[q] * Z * (m[None, :] < r[:, None])  # the last block's first r samples
    total += start[rows, q] * part.sum(axis=1)
    out[ok] = 2.0 / Nk * np.abs(total)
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
