"""EN 50317 statistics of a contact force record."""
from __future__ import annotations

import numpy as np
from scipy.signal import butter, sosfiltfilt

__all__ = ["lowpass", "en50317_statistics"]


def lowpass(t: np.ndarray, F: np.ndarray, cutoff_hz: float = 20.0) -> np.ndarray:
    """Zero-phase 4th-order Butterworth low-pass of a uniformly sampled record (EN 50317: 20 Hz)."""
    dt = float(np.median(np.diff(t)))
    nyq = 0.5 / dt
    if cutoff_hz >= nyq:
        return F.copy()
    sos = butter(4, cutoff_hz / nyq, output="sos")
    return sosfiltfilt(sos, F)


def en50317_statistics(t, F, start: float = 0.0, end: float | None = None,
                       cutoff_hz: float = 20.0) -> dict:
    """Mean, std, max, min, mean +/- 3 std of the low-passed force over [start, end] [N],
    and the share of samples without contact (raw force <= 0) [%]."""
    t = np.asarray(t, dtype=float)
    F = np.asarray(F, dtype=float)
    ok = np.isfinite(t) & np.isfinite(F)
    t, F = t[ok], F[ok]
    if t.size < 8:
        return {"samples": int(t.size), "note": "too few samples for statistics"}
    Ff = lowpass(t, F, cutoff_hz)
    end = t[-1] if end is None else end
    sel = (t >= start) & (t <= end)
    if sel.sum() < 8:
        return {"samples": int(sel.sum()), "note": f"the evaluation window [{start:g}, {end:g}] s "
                                                   "holds too few samples"}
    w, raw = Ff[sel], F[sel]
    mean, std = float(w.mean()), float(w.std())
    return {"window_s": [float(t[sel][0]), float(t[sel][-1])], "samples": int(sel.sum()),
            "mean": mean, "std": std, "max": float(w.max()), "min": float(w.min()),
            "stat_max": mean + 3 * std, "stat_min": mean - 3 * std,
            "contact_loss_pct": float(100.0 * np.mean(raw <= 0.0)), "lowpass_hz": cutoff_hz}
