"""EN 50317 statistics of a contact force record."""
from __future__ import annotations

import numpy as np

from .butterworth import butterworth_sos, zero_phase

__all__ = ["FILTERS", "filter_gain", "filter_description", "lowpass", "filtered_window", "harmonic_std",
           "en50317_statistics", "window_max", "window_sensitivity", "harmonics_of_record", "uniform"]

#: The low-pass filters the statistics take: a zero-phase Butterworth (EN 50317's measurement
#: practice) or the ideal band limit (what the closed form's sigma, Eq. 45, is).
FILTERS = ("butterworth", "ideal")


def uniform(t, *ys):
    """(t, *ys) on a uniform grid: as they are if uniformly sampled already, else resampled
    at their shortest spacing (at most a million samples) by cubic splines (a record of an adaptive step; the splines'
    error at 20 Hz and 4 ms is 2e-4 of the amplitude, (omega dt)^4 / 384)."""
    t = np.asarray(t, dtype=float)
    d = np.diff(t)
    if t.size < 4 or d.max() - d.min() <= 1e-9 * d.max():
        return (t, *ys)
    from scipy.interpolate import CubicSpline
    dt = max(float(d.min()), (t[-1] - t[0]) / 1e6)  # at most a million samples
    n = int(np.floor((t[-1] - t[0]) / dt + 1e-9)) + 1
    tu = t[0] + dt * np.arange(n)
    return (tu, *(CubicSpline(t, np.asarray(y, dtype=float))(tu) for y in ys))


def _check_filter(kind: str, order: int) -> None:
    if kind not in FILTERS:
        raise ValueError(f"filter kind must be one of {list(FILTERS)} (got {kind!r})")
    if kind == "butterworth" and not (isinstance(order, (int, np.integer)) and not isinstance(order, bool)
                                      and order >= 1):
        raise ValueError(f"filter order must be an integer >= 1 (got {order!r})")


def filter_gain(f_hz, cutoff_hz: float, kind: str = "butterworth", order: int = 4):
    """Amplitude gain of the zero-phase low-pass on a harmonic at ``f_hz`` [Hz]: the Butterworth
    of ``order`` applied forward and backward, 1 / (1 + (f/fc)^(2 order)) (the analogue
    prototype's; the digital filter's, by the bilinear transform at a sampling rate fs,
    differs by a relative O((f/fs)^2)), or the ideal band limit, 1 below ``cutoff_hz`` and 0
    from it on. Vectorised over ``f_hz``."""
    _check_filter(kind, order)
    r = np.abs(np.asarray(f_hz, dtype=float)) / cutoff_hz
    if kind == "ideal":
        return np.where(r < 1.0, 1.0, 0.0)
    return 1.0 / (1.0 + r ** (2 * order))


def filter_description(cutoff_hz: float, kind: str = "butterworth", order: int = 4) -> dict:
    """The filter as the summaries report it."""
    return {"kind": kind, "order": None if kind == "ideal" else int(order), "cutoff_hz": cutoff_hz,
            "zero_phase": True}


def lowpass(t: np.ndarray, F: np.ndarray, cutoff_hz: float = 20.0, kind: str = "butterworth",
            order: int = 4) -> np.ndarray:
    """Zero-phase low-pass of a uniformly sampled record: a Butterworth of ``order`` forward and
    backward (EN 50317: 4th order, 20 Hz), or ``kind="ideal"``, the band limit of the record's
    discrete Fourier transform (the bins at and above ``cutoff_hz`` zeroed)."""
    _check_filter(kind, order)
    F = np.asarray(F, dtype=float)
    dt = float(np.median(np.diff(t)))
    nyq = 0.5 / dt
    if kind == "ideal":
        spec = np.fft.rfft(F)
        spec[np.fft.rfftfreq(F.size, dt) >= cutoff_hz] = 0.0
        return np.fft.irfft(spec, F.size)
    if cutoff_hz >= nyq:
        return F.copy()
    return zero_phase(butterworth_sos(order, cutoff_hz / nyq), F)


def filtered_window(t, F, sel, cutoff_hz: float = 20.0, kind: str = "butterworth", order: int = 4) -> np.ndarray:
    """The low-passed force at the samples ``sel`` (a boolean mask of the evaluation window)
    of a uniformly sampled record: the Butterworth runs over the whole record (its edge
    transients stay outside the window), the ideal band limit over the window's samples
    alone, their mean removed and added back."""
    t, F = np.asarray(t, dtype=float), np.asarray(F, dtype=float)
    if kind == "ideal":
        _check_filter(kind, order)
        w = F[sel]
        m = w.mean()
        return m + lowpass(t[sel], w - m, cutoff_hz, "ideal")
    return lowpass(t, F, cutoff_hz, kind, order)[sel]


def harmonic_std(F_n, f_hz, cutoff_hz: float = 20.0, kind: str = "butterworth", order: int = 4) -> np.ndarray:
    """sigma [N] of F_m + sum_n Re(F_n exp(i 2 pi f_n t)) after the zero-phase low-pass:
    sqrt(1/2 sum |F_n|^2 g(f_n)^2), g = :func:`filter_gain` (with the ideal filter, Eq. 45).
    ``F_n`` and ``f_hz`` broadcast; the sum runs over the last axis."""
    g = filter_gain(f_hz, cutoff_hz, kind, order)
    return np.sqrt(0.5 * np.sum(np.abs(np.asarray(F_n)) ** 2 * g ** 2, axis=-1))


def en50317_statistics(t, F, start: float = 0.0, end: float | None = None,
                       cutoff_hz: float = 20.0, kind: str = "butterworth", order: int = 4) -> dict:
    """Mean, std, actual max and min, mean +/- 3 std of the low-passed force over [start, end]
    [N] (the filter of ``kind`` and ``order``, described under ``filter``), the actual max and
    min of the raw force, the share of samples without contact (raw force <= 0) [%], and sigma
    both ways: ``std_butterworth`` (zero-phase Butterworth of ``order``, 4 with the ideal
    filter) and ``std_ideal`` (the window's samples band-limited below ``cutoff_hz``)."""
    _check_filter(kind, order)
    t = np.asarray(t, dtype=float)
    F = np.asarray(F, dtype=float)
    ok = np.isfinite(t) & np.isfinite(F)
    t, F = uniform(t[ok], F[ok])
    if t.size < 8:
        return {"samples": int(t.size), "note": "too few samples for statistics"}
    end = t[-1] if end is None else end
    sel = (t >= start) & (t <= end)
    if sel.sum() < 8:
        return {"samples": int(sel.sum()), "note": f"the evaluation window [{start:g}, {end:g}] s "
                                                   "holds too few samples"}
    bw_order = 4 if kind == "ideal" else order
    butterworth = filtered_window(t, F, sel, cutoff_hz, "butterworth", bw_order)
    ideal = filtered_window(t, F, sel, cutoff_hz, "ideal")
    w, raw = (ideal if kind == "ideal" else butterworth), F[sel]
    mean, std = float(w.mean()), float(w.std())
    return {"window_s": [float(t[sel][0]), float(t[sel][-1])], "samples": int(sel.sum()),
            "mean": mean, "std": std, "max": float(w.max()), "min": float(w.min()),
            "stat_max": mean + 3 * std, "stat_min": mean - 3 * std,
            "max_raw": float(raw.max()), "min_raw": float(raw.min()),
            "contact_loss_pct": float(100.0 * np.mean(raw <= 0.0)), "lowpass_hz": cutoff_hz,
            "std_butterworth": float(butterworth.std()), "std_ideal": float(ideal.std()),
            "filter": filter_description(cutoff_hz, kind, order)}


def window_max(t, y, start: float = 0.0, end: float | None = None) -> float | None:
    """Largest value of a record over [start, end] (e.g. the steady-arm uplift [m])."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    end = t[-1] if end is None and t.size else end
    sel = (t >= start) & (t <= end) & np.isfinite(y)
    return float(y[sel].max()) if sel.any() else None


def window_sensitivity(t, F, x, start: float, end: float | None, span_length: float,
                       cutoff_hz: float = 20.0, kind: str = "butterworth", order: int = 4) -> dict | None:
    """How much sigma moves when one more span is left out of the evaluation window at its
    start, at its end, or at both [%]: the window excludes enough of the line's ends when
    each is under 1 %. ``x`` is the pantograph's position record [m] (gives the span time);
    sigma with the filter of ``kind`` and ``order`` (:func:`en50317_statistics`)."""
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    if t.size < 2:
        return None
    end = float(t[-1]) if end is None else min(end, float(t[-1]))
    start = max(start, float(t[0]))
    speed = (x[-1] - x[0]) / (t[-1] - t[0]) if t.size > 1 and t[-1] > t[0] else 0.0
    if not speed > 0:
        return None
    ts = span_length / speed
    base = en50317_statistics(t, F, start, end, cutoff_hz, kind, order).get("std")
    if base is None or end - start <= 3 * ts:
        return None
    out = {"span_time_s": ts, "std": base}
    for key, (a, b) in {"one_more_span_at_start": (start + ts, end), "one_more_span_at_end": (start, end - ts),
                        "one_more_span_at_both": (start + ts, end - ts)}.items():
        s = en50317_statistics(t, F, a, b, cutoff_hz, kind, order).get("std")
        if s is None:
            return None
        out[key + "_pct"] = 100.0 * (s / base - 1.0)
    out["under_1_pct"] = all(abs(v) < 1.0 for k, v in out.items() if k.endswith("_pct"))
    return out


def harmonics_of_record(x, F, span, n):
    """Amplitudes of exp(i 2 pi n x / span) in F(x) (x: contact position), by least squares
    weighted with a Hann window: what is not a harmonic of the span (the decaying ring of the
    start-up near the moving-frame resonance) then leaks into them by orders of magnitude less.
    Returns (complex amplitudes F_n, the mean)."""
    cols = [np.ones_like(x)]
    for k in n:
        cols += [np.cos(2 * np.pi * k * x / span), np.sin(2 * np.pi * k * x / span)]
    w = np.sqrt(np.hanning(x.size) + 1e-12)
    coef = np.linalg.lstsq(np.column_stack(cols) * w[:, None], F * w, rcond=None)[0]
    return coef[1::2] - 1j * coef[2::2], coef[0]
