"""Plots: the one matplotlib set-up (a file backend, no display) and the run's figure."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .stats import lowpass

__all__ = ["pyplot", "contact_force_figure"]


def pyplot():
    """matplotlib.pyplot on the Agg backend (figures go to files; no display is needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def contact_force_figure(path: Path, sc, t, data) -> None:
    """The run's plot: the whole run (low-passed force), then the last 130 m the trailing
    (or only) pantograph ran, in detail (raw and low-passed force; wire height at the
    contact), against position."""
    plt = pyplot()

    ev = sc.evaluation
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), layout="constrained")
    last = sc.pantographs[-1].position
    x_end = float(data[last][-1])
    for role in sc.pantographs:
        x, F = data[role.position], data[role.force]
        Ff = lowpass(t, F, ev.lowpass_hz, ev.filter, ev.filter_order)
        axes[0].plot(x, Ff, lw=0.6, label=role.name)
        near = (x >= x_end - 130.0) & (x <= x_end)  # the same stretch of line for every pantograph
        axes[1].plot(x[near], F[near], lw=0.5, alpha=0.5, label=f"{role.name}: raw")
        axes[1].plot(x[near], Ff[near], lw=1.0, label=f"{role.name}: < {ev.lowpass_hz:g} Hz")
        if role.height:
            axes[2].plot(x[near], 1e3 * data[role.height][near], lw=0.8, label=role.name)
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
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)
