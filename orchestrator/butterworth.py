"""The zero-phase digital Butterworth low-pass of EN 50317's measurement practice.

The filter is designed and applied here, with numpy alone, rather than with ``scipy.signal``,
whose import alone costs a run about twice what starting Python with numpy and scipy.linalg
does. The design is the classical one (e.g. Oppenheim & Schafer, ch. 7):
the analogue prototype's poles p_k = exp(i pi (2k + N - 1) / 2N), k = 1 .. N, scaled to the
pre-warped cut-off 2 fs tan(pi fc / fs), mapped by the bilinear transform, all zeros at z = -1,
and grouped into second-order sections of conjugate poles (one first-order section for an
odd order). The zero-phase application runs the sections forward and backward over the
record extended at both ends by its odd reflection, each pass started from the sections'
steady state for the first value, as scipy's ``sosfiltfilt`` does by default (the tests
compare the two, to rounding).

Both passes are convolutions with the cascade's impulse response, made with numpy's FFT: a
response computed by the sections' recursion over as many samples as it takes to decay below
IMPULSE_FLOOR of its largest value (the filter's memory), and the steady state for the first
value as that value held before the record for as long. Neither scipy nor a loop over the
record is needed, and the result is the recursion's to rounding.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["butterworth_sos", "impulse_response", "memory", "steady_filter", "zero_phase", "IMPULSE_FLOOR"]


def butterworth_sos(order: int, wn: float) -> np.ndarray:
    """Second-order sections [b0, b1, b2, 1, a1, a2] (rows) of the digital Butterworth
    low-pass of ``order`` with the cut-off ``wn`` as a fraction of the Nyquist frequency
    (0 < wn < 1); the poles nearest the unit circle in the last section, the gain in the first."""
    if not 0.0 < wn < 1.0:
        raise ValueError(f"the cut-off must lie between 0 and the Nyquist frequency (got {wn!r} of it)")
    warped = 4.0 * np.tan(np.pi * wn / 2.0)  # 2 fs tan(pi fc / fs) at fs = 2
    # the analogue prototype's poles in the upper left quarter (their conjugates are the
    # others), farthest from the imaginary axis first; the odd order's real pole -1
    k = np.arange(1, order // 2 + 1)
    upper = warped * np.exp(1j * np.pi * (2 * k + order - 1) / (2 * order))[::-1]
    real = [-warped] if order % 2 else []
    gain = warped ** order / np.real(np.prod(4.0 - upper) * np.prod(4.0 - upper.conj()) * np.prod(4.0 - np.array(real)))
    rows = []
    for p in real:  # the bilinear transform z = (4 + p) / (4 - p); all zeros at z = -1
        rows.append([1.0, 1.0, 0.0, 1.0, -(4.0 + p) / (4.0 - p), 0.0])
    for p in upper:
        q = (4.0 + p) / (4.0 - p)
        rows.append([1.0, 2.0, 1.0, 1.0, -2.0 * q.real, abs(q) ** 2])
    sos = np.array(rows)
    sos[0, :3] *= gain
    return sos


#: The impulse response is cut where it has decayed below this share of its largest value
IMPULSE_FLOOR = 1e-20


def impulse_response(sos: np.ndarray, n: int) -> np.ndarray:
    """The first ``n`` samples of the cascade's impulse response, by its recursion (transposed
    direct form II, section by section)."""
    h = np.zeros(n)
    h[0] = 1.0
    for b0, b1, b2, a0, a1, a2 in (sos / sos[:, 3:4]).tolist():
        x = h.tolist()
        y = [0.0] * n
        z0 = z1 = 0.0
        for i, xi in enumerate(x):
            yi = b0 * xi + z0
            z0 = b1 * xi - a1 * yi + z1
            z1 = b2 * xi - a2 * yi
            y[i] = yi
        h = np.array(y)
    return h


@lru_cache(maxsize=16)
def _response(data: bytes, sections: int) -> np.ndarray:
    """The impulse response of the sections ``data`` (their bytes) over their memory."""
    sos = np.frombuffer(data).reshape(sections, 6)
    return impulse_response(sos, memory(sos))


def memory(sos: np.ndarray) -> int:
    """The samples after which the cascade's impulse response has decayed below
    IMPULSE_FLOOR of its largest value: from its slowest pole, radius r, where r^m (times m^3 for
    the poles it shares with other sections) falls below the floor."""
    radii = [abs(np.roots(row[3:])).max() if row[5] else abs(row[4] / row[3]) for row in sos]
    r = max(radii)
    return int(np.ceil((np.log(IMPULSE_FLOOR) - 3.0 * np.log(1.0 - r)) / np.log(r))) + 8 * sos.shape[0]


def steady_filter(h: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``x`` through the filter of impulse response ``h`` (its first sample ``x[0]`` held before
    it for as long as ``h`` lasts: the filter's steady state for that value), by FFT."""
    m = h.size
    u = np.concatenate([np.full(m, x[0]), x])
    size = 1 << int(np.ceil(np.log2(u.size + m - 1)))
    y = np.fft.irfft(np.fft.rfft(u, size) * np.fft.rfft(h, size), size)
    return y[m:m + x.size]


def zero_phase(sos: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``x`` filtered forward and backward (no phase shift, the squared gain): the record
    extended by odd reflection at both ends by 3 (2 sections + 1) samples less the first-order
    sections' missing coefficients, each pass started in the steady state of its first value."""
    x = np.asarray(x, dtype=float)
    single = int(min(np.sum(sos[:, 2] == 0.0), np.sum(sos[:, 5] == 0.0)))
    pad = 3 * (2 * sos.shape[0] + 1 - single)
    if x.size <= pad:
        raise ValueError(f"the record must have more than {pad} samples for this filter (got {x.size})")
    ext = np.concatenate([2.0 * x[0] - x[pad:0:-1], x, 2.0 * x[-1] - x[-2:-pad - 2:-1]])
    h = _response(sos.tobytes(), sos.shape[0])
    y = steady_filter(h, ext)
    y = steady_filter(h, y[::-1])[::-1]
    return y[pad:-pad]
