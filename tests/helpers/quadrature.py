"""Direct numerical quadrature of the Fourier integral of Eq. 8, independent of the residues.

W(xi)/F = 1/(2 pi) * integral_{-inf}^{inf} exp(-i kappa xi) / D(kappa) dkappa
        = 1/(2 pi) * integral_0^inf [G_e(kappa) cos(kappa xi) - i G_o(kappa) sin(kappa xi)] dkappa
with G_e = g(kappa) + g(-kappa), G_o = g(kappa) - g(-kappa), g = 1/D. The positive half-line
is cut at the (sharp) resonance peaks near the real parts of the roots; each piece is done by
QUADPACK's oscillatory rule (QAWO) and the tail by its Fourier rule (QAWF).
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import quad

from catenary_model import dispersion_coefficients, poles


def quad_displacement(xi: float, omega: float, v: float, params) -> complex:
    lam, eta, tau, sig = (complex(c) for c in dispersion_coefficients(omega, v, params))

    def g(k):
        return 1.0 / (((lam * k + eta) * k + tau) * k + sig)

    def ge(k):
        return g(k) + g(-k)

    def go(k):
        return g(k) - g(-k)

    kap = poles(omega, v, params).kappa
    kap = kap[np.isfinite(kap)]
    pts = {0.0}
    for r in kap:
        w = abs(r.imag)
        if w > 2.0:  # a strongly damped root leaves no peak on the real axis
            continue
        for s in (0.0, 1, 3, 10, 30, 100, 300):
            for sgn in (-1, 1):
                x = abs(r.real) + sgn * s * w
                if x > 0:
                    pts.add(x)
    K = max(60.0, 4 * max(abs(r.real) for r in kap))
    pts = sorted(p for p in pts if p < K) + [K]
    a_xi = abs(xi)
    s_sign = 1.0 if xi >= 0 else -1.0
    total = 0j
    opts = dict(limit=400, epsabs=1e-18, epsrel=1e-11)
    for a, b in zip(pts[:-1], pts[1:]):
        for part in (np.real, np.imag):
            unit = 1.0 if part is np.real else 1j
            if a_xi > 0:
                c = quad(lambda k: part(ge(k)), a, b, weight="cos", wvar=a_xi, **opts)[0]
                s = quad(lambda k: part(go(k)), a, b, weight="sin", wvar=a_xi, **opts)[0]
            else:
                c = quad(lambda k: part(ge(k)), a, b, **opts)[0]
                s = 0.0
            total += unit * (c - 1j * s_sign * s)
    for part in (np.real, np.imag):
        unit = 1.0 if part is np.real else 1j
        if a_xi > 0:
            c = quad(lambda k: part(ge(k)), K, np.inf, weight="cos", wvar=a_xi, limlst=200,
                     epsabs=1e-18)[0]
            s = quad(lambda k: part(go(k)), K, np.inf, weight="sin", wvar=a_xi, limlst=200,
                     epsabs=1e-18)[0]
        else:
            c = quad(lambda k: part(ge(k)), K, np.inf, limit=400, epsabs=1e-18)[0]
            s = 0.0
        total += unit * (c - 1j * s_sign * s)
    return total / (2.0 * np.pi)
