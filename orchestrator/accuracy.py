"""A-posteriori estimate of the error the communication step causes: the coupling's and the
FMUs' own stepping at that step, by Richardson extrapolation.

A result X_h of a scheme of order p in the step h is X + C h^p + ..., so its error is
(X_h - X_2h) / (2^p - 1). The run is repeated at 2 h and 4 h (the *companion runs*); the
order is observed from the three, p = log2(|X_2h - X_4h| / |X_h - X_2h|) over each
pantograph's largest span harmonics (or its sigma), and used where it is within
ORDER_TRUST of the algorithm's nominal order (NOMINAL_ORDER); otherwise, or without a
usable 4 h run, the nominal order stands in (far from it, the runs are not yet in the
range where the error goes as h^p). The quantities are those of EN 50317: sigma of the
low-passed contact force over the evaluation window, and the amplitudes of the span
harmonics of the force (with ``[evaluation] span_length``) up to the low-pass frequency,
those above HARMONIC_SHARE of the largest. All three runs are measured at the samples they
share (every 4th of the run at h), so that the digital low-pass, whose response depends
on the sampling rate, is the same filter for each.

The adaptive algorithm (:class:`~orchestrator.algorithms.Adaptive`) controls its steps by a
local estimate instead, which costs no further steps: the interface defect of each step.
"""
from __future__ import annotations

import math

import numpy as np

from .stats import filtered_window, harmonics_of_record

__all__ = ["NOMINAL_ORDER", "ORDER_TRUST", "HARMONIC_SHARE", "force_measures", "richardson", "estimate"]

#: The order in the communication step of each algorithm's error where it cannot be observed
#: (iterative: third order with the FMUs' parabolic input interpolation)
NOMINAL_ORDER = {"jacobi": 1.0, "gauss-seidel": 1.0, "auto": 2.0, "iterative": 3.0}

#: The observed order is used where it is within this of the nominal one
ORDER_TRUST = 1.0

#: Harmonics whose amplitude is above this share of the largest are the "largest harmonics"
HARMONIC_SHARE = 0.02


def force_measures(t, F, x, start: float, end: float | None, lowpass_hz: float, span: float | None,
                   kind: str = "butterworth", order: int = 4) -> dict | None:
    """sigma [N] of the force ``F`` low-passed (the filter of ``kind`` and ``order``,
    :func:`~orchestrator.stats.filtered_window`) over [start, end] and, with a span length
    ``span`` [m] and contact positions ``x`` [m], the complex amplitudes of the force's span
    harmonics n = 1 .. (the last below ``lowpass_hz``) over that window; None if the window
    holds fewer than 8 samples."""
    t, F = np.asarray(t, float), np.asarray(F, float)
    end = t[-1] if end is None else end
    sel = (t >= start - 1e-12) & (t <= end + 1e-12)
    if np.count_nonzero(sel) < 8:
        return None
    out = {"sigma": float(np.std(filtered_window(t, F, sel, lowpass_hz, kind, order))), "n": [],
           "harmonics": np.zeros(0, complex)}
    if span and x is not None and np.count_nonzero(sel) > 8:
        xs = np.asarray(x, float)[sel]
        v = (xs[-1] - xs[0]) / (t[sel][-1] - t[sel][0])
        n_max = int(math.floor(lowpass_hz * span / v)) if v > 0 else 0
        if n_max >= 1:
            out["n"] = list(range(1, n_max + 1))
            out["harmonics"] = harmonics_of_record(xs, F[sel], span, out["n"])[0]
    return out


def richardson(fine: float | np.ndarray, coarse, order: float):
    """The error of ``fine`` (step h) from ``coarse`` (2 h) for a scheme of ``order``."""
    return np.abs(np.asarray(fine) - np.asarray(coarse)) / (2.0 ** order - 1.0)


def _observed_order(m: dict, c: dict, d: dict | None, big, nominal: float) -> float | None:
    if d is None:
        return None
    if big.any():
        d1 = np.linalg.norm(m["harmonics"][big] - c["harmonics"][big])
        d2 = np.linalg.norm(c["harmonics"][big] - d["harmonics"][big])
    else:
        d1, d2 = abs(m["sigma"] - c["sigma"]), abs(c["sigma"] - d["sigma"])
    if not (d1 > 0 and d2 > 0):
        return None
    p = math.log2(d2 / d1)
    return float(p) if abs(p - nominal) <= ORDER_TRUST else None


def estimate(main: dict, coarse: dict, coarser: dict | None, nominal: float) -> dict:
    """The estimated errors of one pantograph's measures ``main`` (:func:`force_measures` of
    the run at h) from those of the companion runs at 2 h (``coarse``) and 4 h (``coarser``,
    or None), all at the same samples: sigma's [N] and relative, and each largest
    harmonic's relative one."""
    h = main["harmonics"]
    big = np.abs(h) > HARMONIC_SHARE * np.abs(h).max() if h.size else np.zeros(0, bool)
    p = _observed_order(main, coarse, coarser, big, nominal)
    order = nominal if p is None else p
    s_err = float(richardson(main["sigma"], coarse["sigma"], order))
    out = {"order": round(order, 3), "order_observed": p is not None, "sigma_N": s_err,
           "sigma_rel": s_err / main["sigma"] if main["sigma"] > 0 else None,
           "harmonics_rel": {}, "harmonics_rel_max": None}
    if big.any():
        err = richardson(h[big], coarse["harmonics"][big], order) / np.abs(h[big])
        out["harmonics_rel"] = {str(n): float(e) for n, e in zip(np.asarray(main["n"])[big], err)}
        out["harmonics_rel_max"] = float(err.max())
    return out
