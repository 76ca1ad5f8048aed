"""Plots: the one matplotlib set-up (a file backend, no display) and the run's figure."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .stats import lowpass

__all__ = ["pyplot", "warm_up", "pixel_envelope", "contact_force_figure", "DPI", "PNG_OPTIONS"]

#: The resolution of the run's figures [dots per inch]
DPI = 110
#: How the run's figures are compressed: zlib's fastest level (the file is some 30 % larger,
#: its encoding several times faster than at the default level)
PNG_OPTIONS = {"compress_level": 1}


def pyplot():
    """matplotlib.pyplot on the Agg backend (figures go to files; no display is needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def warm_up() -> None:
    """Draw a small figure into memory: what a process's first figure costs besides itself
    (the fonts found and loaded, the glyphs rendered, the PNG writer loaded) is then paid."""
    import io
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(2, 1.5))
    ax.plot([0, 1], [0, 1], label="x [m] 0123456789")
    ax.set_title("warm-up", fontsize=9)
    ax.legend(fontsize=7)
    fig.savefig(io.BytesIO(), dpi=DPI, format="png", pil_kwargs=PNG_OPTIONS)
    plt.close(fig)


def pixel_envelope(x, y, pixels: int):
    """(x, y) thinned to what ``pixels`` columns show: a record of more than 4 points per
    column becomes, per column (equal runs of samples, ``x`` ascending), its smallest and
    largest value in the order they come; a shorter one is returned as it is. The drawn line
    covers the same pixels, at a cost that no longer grows with the record."""
    x, y = np.asarray(x), np.asarray(y)
    n = x.size
    if n <= 4 * pixels:
        return x, y
    per = n // pixels
    m = per * pixels
    ys = y[:m].reshape(pixels, per)
    lo, hi = np.argmin(ys, axis=1), np.argmax(ys, axis=1)
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    rows = np.arange(pixels)
    idx = np.stack([rows * per + first, rows * per + second], axis=1).ravel()
    idx = np.concatenate([idx, np.arange(m, n)])  # the remainder as it is
    return x[idx], y[idx]


def contact_force_figure(path: Path, sc, t, data) -> None:
    """The run's plot: the whole run (low-passed force), then the last 130 m the trailing
    (or only) pantograph ran, in detail (raw and low-passed force; wire height at the
    contact), against position."""
    plt = pyplot()

    ev = sc.evaluation
    width = 9.0
    fig, axes = plt.subplots(3, 1, figsize=(width, 8))
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.06, top=0.96, hspace=0.32)  # no layout engine: fast
    px = int(0.89 * width * DPI)  # the axes' width in pixels
    last = sc.pantographs[-1].position
    x_end = float(data[last][-1])
    for role in sc.pantographs:
        x, F = data[role.position], data[role.force]
        Ff = lowpass(t, F, ev.lowpass_hz, ev.filter, ev.filter_order)
        axes[0].plot(*pixel_envelope(x, Ff, px), lw=0.6, label=role.name)
        near = (x >= x_end - 130.0) & (x <= x_end)  # the same stretch of line for every pantograph
        axes[1].plot(*pixel_envelope(x[near], F[near], px), lw=0.5, alpha=0.5, label=f"{role.name}: raw")
        axes[1].plot(*pixel_envelope(x[near], Ff[near], px), lw=1.0, label=f"{role.name}: < {ev.lowpass_hz:g} Hz")
        if role.height:
            axes[2].plot(*pixel_envelope(x[near], 1e3 * data[role.height][near], px), lw=0.8, label=role.name)
    i0 = int(np.searchsorted(t, ev.start))
    if i0 < t.size:
        axes[0].axvline(float(data[last][i0]), color="k", ls=":", lw=0.8)
    axes[0].set_title((sc.title or "co-simulation") + f" - contact force < {ev.lowpass_hz:g} Hz "
                      "(dotted: start of the evaluation window)", fontsize=9)
    axes[0].set_ylabel("contact force [N]")
    axes[1].set_ylabel("contact force [N]")
    axes[1].set_title("the last 130 m of line passed by every pantograph", fontsize=9)
    axes[2].set_ylabel("wire height at the contact [mm]")
    axes[2].set_xlabel("position x [m]")
    for ax in axes:
        ax.legend(fontsize=7, ncol=2)
    fig.savefig(path, dpi=DPI, format="png", pil_kwargs=PNG_OPTIONS)
    plt.close(fig)
