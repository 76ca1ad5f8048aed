"""Dispersion polynomial of the moving-load problem and its roots (paper Eqs. 8-11, 34).

For a load ``F exp(i Omega t) delta(x - v t)`` the steady response is
``w = W(xi) exp(i Omega t)`` with ``xi = x - v t`` and

    W(xi) = F/(2 pi) * integral exp(-i kappa xi) / D(kappa) dkappa,
    D(kappa) = lam kappa^3 + eta kappa^2 + tau kappa + sig                (Eq. 8)

    lam = i beta T v
    eta = T - mu v^2 + i beta T Omega
    tau = i c v - 2 mu Omega v,           c = alpha mu + beta k
    sig = k + i c Omega - mu Omega^2

The paper gives Cardano's formulas for the three roots (Eqs. 9-11). They cancel badly when
``lam`` is small (one root goes to infinity as v -> 0). Here, with q the roots of the
quadratic ``eta k^2 + tau k + sig`` (a cancellation-free formula; Eq. 34 at v = 0) and
``eps = |lam q| / |eta|``:

- eps = 0 (v = 0, ASM1) or eps < 1e-15: the quadratic's two roots; the third root's share
  of any receptance is below round-off;
- eps < 1e-2: the two small roots by Newton on D from q, the large one by Vieta
  (sum of roots = -eta/lam);
- otherwise: eigenvalues of the balanced companion matrix polished by Newton on D.

Roots are classified by the sign of their imaginary part only.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pcosim_base import ParameterError
from .parameters import ASM1Parameters, ASM2Parameters

__all__ = ["dispersion_coefficients", "Poles", "poles", "labelled_poles", "asm1_poles"]

StringParameters = ASM1Parameters | ASM2Parameters

_NEWTON_STEPS = 3


def dispersion_coefficients(omega, v, params: StringParameters):
    """Coefficients (lam, eta, tau, sig) of D(kappa) (Eq. 8), broadcast over omega and v.

    Parameters
    ----------
    omega : array_like
        Angular frequency of the load [rad/s], any real value (negative too).
    v : array_like
        Load speed [m/s], >= 0.
    params : ASM1Parameters or ASM2Parameters
    """
    omega = np.asarray(omega, dtype=float)
    v = np.asarray(v, dtype=float)
    if np.any(v < 0) or not np.all(np.isfinite(v)):
        bad = v[(v < 0) | ~np.isfinite(v)].flat[0]
        raise ParameterError(f"parameter 'v' must be >= 0 m/s (got {bad:g})")
    if not np.all(np.isfinite(omega)):
        raise ParameterError("parameter 'omega' must be finite")
    omega, v = np.broadcast_arrays(omega, v)
    T, k, mu, c, beta = params.T, params.k, params.mu, params.c, params.beta
    with np.errstate(over="ignore", invalid="ignore"):
        lam = 1j * beta * T * v
        eta = T - mu * v**2 + 1j * beta * T * omega
        tau = 1j * c * v - 2.0 * mu * omega * v
        sig = k + 1j * c * omega - mu * omega**2
    out = tuple(np.asarray(x, dtype=complex) for x in (lam, eta, tau, sig))
    if not all(np.all(np.isfinite(x)) for x in out):
        raise ParameterError(
            f"the dispersion coefficients overflow: |omega| up to {np.max(np.abs(omega)):g} rad/s "
            f"and v up to {np.max(v):g} m/s are out of range for these string parameters")
    return out


@dataclass(frozen=True)
class Poles:
    """Roots of D(kappa) for an array of (omega, v).

    Attributes
    ----------
    kappa : ndarray, shape (..., 3), complex
        The roots [1/m]. Where D is quadratic (lam = 0) the third entry is NaN.
    dD : ndarray, shape (..., 3), complex
        D'(kappa_j) = lam prod_{q != j}(kappa_j - kappa_q) (eta (kappa_j - kappa_q) if quadratic);
        NaN where the root does not exist.
    below : ndarray of bool, shape (..., 3)
        Im kappa < 0: waves ahead of the load (xi > 0).
    above : ndarray of bool, shape (..., 3)
        Im kappa > 0: waves behind the load (xi < 0).
    """

    kappa: np.ndarray
    dD: np.ndarray
    below: np.ndarray
    above: np.ndarray

    @property
    def n_below(self) -> np.ndarray:
        return self.below.sum(axis=-1)


def _quadratic_roots(a, b, c):
    """Both roots of a x^2 + b x + c without cancellation."""
    disc = np.sqrt(b * b - 4.0 * a * c)
    sign = np.where((np.conj(b) * disc).real >= 0.0, 1.0, -1.0)
    q = -0.5 * (b + sign * disc)
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = q / a
        r2 = np.where(q != 0, c / q, -b / (2.0 * a))
    return r1, r2


def _horner_newton(r, a3, a2, a1, a0, steps):
    for _ in range(steps):
        f = ((a3 * r + a2) * r + a1) * r + a0
        df = (3.0 * a3 * r + 2.0 * a2) * r + a1
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(df != 0, f / df, 0.0)
        r = r - np.where(np.isfinite(step), step, 0.0)
    return r


def _cubic_roots(lam, eta, tau, sig):
    """Roots of lam x^3 + eta x^2 + tau x + sig, lam != 0, arrays of shape (n,)."""
    n = lam.shape[0]
    comp = np.zeros((n, 3, 3), dtype=complex)
    comp[:, 0, 0] = -eta / lam
    comp[:, 0, 1] = -tau / lam
    comp[:, 0, 2] = -sig / lam
    comp[:, 1, 0] = 1.0
    comp[:, 2, 1] = 1.0
    r = np.linalg.eigvals(comp)  # LAPACK zgeev balances the matrix first
    a3, a2, a1, a0 = (x[:, None] for x in (lam, eta, tau, sig))
    return _horner_newton(r, a3, a2, a1, a0, _NEWTON_STEPS)


def _perturbed_roots(lam, eta, tau, sig, q1, q2):
    """Roots when lam is small (eps = |lam q| / |eta| < 1e-2): the two small roots by Newton
    on the cubic from the quadratic's roots q1, q2, the large one by Vieta."""
    a3, a2, a1, a0 = (x[:, None] for x in (lam, eta, tau, sig))
    small = _horner_newton(np.stack([q1, q2], axis=1), a3, a2, a1, a0, 6)
    big = -eta / lam - small[:, 0] - small[:, 1]
    return np.column_stack([small, big])


def poles(omega, v, params: StringParameters) -> Poles:
    """Roots of the dispersion polynomial for any real omega and any v >= 0 (Eqs. 8-11, 34).

    Vectorised: ``omega`` and ``v`` broadcast together; the result arrays have that shape
    plus a trailing axis of length 3.
    """
    lam, eta, tau, sig = dispersion_coefficients(omega, v, params)
    shape = lam.shape
    lam, eta, tau, sig = (x.ravel() for x in (lam, eta, tau, sig))
    n = lam.size
    kappa = np.full((n, 3), np.nan + 1j * np.nan)
    dD = np.full((n, 3), np.nan + 1j * np.nan)

    # The quadratic eta k^2 + tau k + sig (lam = 0) and how far lam moves its roots:
    # eps = |lam q| / |eta|. Below 1e-15 the third root's share of any receptance is below
    # round-off and it is dropped; below 1e-2 the small roots are perturbed quadratic roots.
    q1, q2 = _quadratic_roots(eta, tau, sig)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        eps = np.abs(lam) * np.maximum(np.abs(q1), np.abs(q2)) / np.abs(eta)
    eps = np.where(lam == 0, 0.0, np.where(np.isfinite(eps), eps, np.inf))
    quad = eps < 1e-15
    if np.any(quad):
        r1, r2 = q1[quad], q2[quad]
        kappa[quad, 0], kappa[quad, 1] = r1, r2
        dD[quad, 0] = eta[quad] * (r1 - r2)
        dD[quad, 1] = eta[quad] * (r2 - r1)
    pert = (~quad) & (eps < 1e-2)
    full = ~(quad | pert)
    for mask, solver in ((pert, "pert"), (full, "eig")):
        if not np.any(mask):
            continue
        if solver == "pert":
            r = _perturbed_roots(lam[mask], eta[mask], tau[mask], sig[mask], q1[mask], q2[mask])
        else:
            r = _cubic_roots(lam[mask], eta[mask], tau[mask], sig[mask])
        kappa[mask] = r
        l = lam[mask][:, None]
        dD[mask] = l * (r - np.roll(r, 1, axis=1)) * (r - np.roll(r, 2, axis=1))

    im = kappa.imag
    exists = np.isfinite(kappa)
    if np.any(exists & (im == 0.0)):
        raise ParameterError(
            "the dispersion polynomial has a real root: the string is undamped at this "
            "(omega, v); give 'alpha' or 'beta' (or ASM1 'c') a positive value"
        )
    below = exists & (im < 0.0)
    above = exists & (im > 0.0)
    return Poles(
        kappa=kappa.reshape(shape + (3,)),
        dD=dD.reshape(shape + (3,)),
        below=below.reshape(shape + (3,)),
        above=above.reshape(shape + (3,)),
    )


def labelled_poles(omega, v, params: StringParameters):
    """The paper's labels (k1, k2, k3) of the roots (Sec. 3.3, Fig. 4).

    k1 is the single root with Im < 0; k2 and k3 have Im > 0, k3 being the one with the
    larger imaginary part (the strongly damped wave below v_c). At v = 0 (quadratic D) k3
    is NaN. Raises ``ParameterError`` where the root count below the axis is not one.
    """
    p = poles(omega, v, params)
    if np.any(p.n_below != 1):
        raise ParameterError(
            "the paper's pole labels need exactly one root with Im < 0; at some (omega, v) "
            f"there are {int(p.n_below[p.n_below != 1].flat[0])}"
        )
    kap = p.kappa
    k1 = np.where(p.below, kap, 0).sum(axis=-1)
    im_above = np.where(p.above, kap.imag, np.inf)
    i2 = np.argmin(im_above, axis=-1)
    im_above_max = np.where(p.above, kap.imag, -np.inf)
    i3 = np.argmax(im_above_max, axis=-1)
    k2 = np.take_along_axis(kap, i2[..., None], axis=-1)[..., 0]
    k3 = np.take_along_axis(kap, i3[..., None], axis=-1)[..., 0]
    n_above = p.above.sum(axis=-1)
    k3 = np.where(n_above >= 2, k3, np.nan + 1j * np.nan)
    return k1, k2, k3


def asm1_poles(omega, v, params: ASM1Parameters):
    """The two ASM1 poles in the paper's closed form, for v < v_c (Eqs. 5-6).

    With Lam = T - mu v^2, A = 4 T mu Omega^2 - c^2 v^2 - 4 Lam k, B = 4 T Omega c,
    p_s = sqrt((sqrt(A^2 + B^2) + A)/2), q_s = sign(B) sqrt((sqrt(A^2 + B^2) - A)/2) (sign(0) = +1):

        k1 = (2 mu v Omega + p_s - i (c v + q_s)) / (2 Lam)
        k2 = (2 mu v Omega - p_s - i (c v - q_s)) / (2 Lam)

    For Omega >= 0, k1 has Im < 0 (ahead of the load) and k2 Im > 0 (behind it).
    Returns ``(k1, k2)``; used to cross-check :func:`poles`.
    """
    omega = np.asarray(omega, dtype=float)
    v = np.asarray(v, dtype=float)
    T, k, mu, c = params.T, params.k, params.mu, params.c
    Lam = T - mu * v**2
    if np.any(Lam <= 0):
        raise ParameterError("asm1_poles: the closed form of Eqs. 5-6 holds for v < v_c only")
    A = 4 * T * mu * omega**2 - c**2 * v**2 - 4 * Lam * k
    B = 4 * T * omega * c
    r = np.hypot(A, B)
    ps = np.sqrt(0.5 * (r + A))
    qs = np.where(B >= 0, 1.0, -1.0) * np.sqrt(np.maximum(0.5 * (r - A), 0.0))
    k1 = (2 * mu * v * omega + ps - 1j * (c * v + qs)) / (2 * Lam)
    k2 = (2 * mu * v * omega - ps - 1j * (c * v - qs)) / (2 * Lam)
    return k1, k2
