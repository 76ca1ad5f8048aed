"""Harmonic analysis of simulated records (lock-in with a Hann window) and hold factors."""
import numpy as np


def lock_in(t, y, freqs_hz):
    """Complex amplitudes A_k with y ~ mean + sum Re(A_k exp(i 2 pi f_k t)), Hann-windowed."""
    w = np.hanning(t.size)
    y = y - np.sum(w * y) / np.sum(w)
    return np.array([2 * np.sum(w * y * np.exp(-2j * np.pi * f * t)) / np.sum(w) for f in freqs_hz])


def hold_factor(omega, h, hold):
    """What reconstructing a sampled sinusoid does to it (its fundamental): ZOH
    exp(-i w h / 2) sinc(w h / 2); FOH (linear between samples) sinc(w h / 2)^2; quadratic
    (the parabola through the samples at the ends of the interval and the one before) by
    quadrature of the interpolant over one interval."""
    omega = np.asarray(omega, dtype=float)
    s = np.sinc(omega * h / 2 / np.pi)
    if hold == "zoh":
        return np.exp(-0.5j * omega * h) * s
    if hold == "foh":
        return s**2
    tau = (np.arange(4000) + 0.5) / 4000  # midpoint rule over [t_n, t_n+1], samples n-1, n, n+1
    lm, l0, l1 = 0.5 * tau * (tau - 1), 1 - tau**2, 0.5 * tau * (tau + 1)
    out = []
    for w in np.atleast_1d(omega):
        z = np.exp(1j * w * h)
        interp = lm / z + l0 + l1 * z  # the interpolant of exp(i w t) on the interval, / exp(i w t_n)
        out.append(np.mean(interp * np.exp(-1j * w * h * tau)))
    return np.array(out) if np.ndim(omega) else out[0]
