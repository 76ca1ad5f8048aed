"""Harmonic analysis of simulated records (lock-in with a Hann window) and hold factors."""
import numpy as np


def lock_in(t, y, freqs_hz):
    """Complex amplitudes A_k with y ~ mean + sum Re(A_k exp(i 2 pi f_k t)), Hann-windowed."""
    w = np.hanning(t.size)
    y = y - np.sum(w * y) / np.sum(w)
    return np.array([2 * np.sum(w * y * np.exp(-2j * np.pi * f * t)) / np.sum(w) for f in freqs_hz])


def hold_factor(omega, h, hold):
    """What holding the samples does to a sinusoid seen at the sample instants: ZOH
    exp(-i w h / 2) sinc(w h / 2); FOH (linear between samples) sinc(w h / 2)^2."""
    s = np.sinc(omega * h / 2 / np.pi)
    return np.exp(-0.5j * omega * h) * s if hold == "zoh" else s**2
