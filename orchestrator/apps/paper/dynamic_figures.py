"""The dynamic part's figures (Figs. 14-16 and 18): each draws one PNG from the part's numbers."""
from __future__ import annotations

import numpy as np

from ...plots import pyplot

__all__ = ["plot_fig14", "plot_fig15", "plot_fig16", "plot_fig18"]


def _grid(n):
    plt = pyplot()
    ncols = 2 if n > 1 else 1
    nrows = (n + ncols - 1) // ncols
    fig, axs = plt.subplots(nrows, ncols, figsize=(11, 3.6 * nrows), layout="constrained", squeeze=False)
    axs = axs.ravel()
    for ax in axs[n:]:
        ax.set_visible(False)
    return plt, fig, axs


def _arr(values):
    """A list with None for the missing values, as floats with NaN."""
    return np.array([np.nan if x is None else x for x in values], dtype=float)


def _n(x) -> str:
    return "-" if x is None else f"{x:.2f}"


def plot_fig14(path, f14):
    plt, fig, axs = _grid(len(f14))
    for ax, (v, d) in zip(axs, f14.items()):
        f = np.asarray(d["frequency_hz"])
        ax.plot(f, d["amplitude_asm2_N"], "o", mfc="none", color="C0", label="ASM2 (our k, μ)")
        ax.plot(f, d["amplitude_fe_N"], "x", color="C3", label="FEM (ours, co-simulation)")
        ax.plot(f, d["amplitude_asm2_paper_values_N"], ".", ms=3, color="0.5", label="ASM2 (paper's k, μ)")
        ax.set_xlim(0, 20)
        ax.set_ylim(bottom=0)
        ax.set_xlabel("Ω [Hz]")
        ax.set_ylabel(r"$|F_n|$ [N]")
        ax.set_title(f"{v} km/h, F_m = {d['F_mean_N']:.1f} N\nσ ideal < 20 Hz: FE {_n(d['sigma_fe_ideal_N'])}, "
                     f"ASM2 {_n(d['sigma_asm2_N'])} N; Butterworth: FE {_n(d['sigma_fe_butterworth_N'])}, "
                     f"ASM2 {_n(d['sigma_asm2_butterworth_N'])} N", fontsize=9)
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=8)
    fig.suptitle("Contact force in the frequency domain, span harmonics below 20 Hz (paper Fig. 14)")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig15(path, f15, span):
    plt, fig, axs = _grid(len(f15))
    for ax, (v, d) in zip(axs, f15.items()):
        ax.plot(d["x_asm2_m"], d["F_asm2_N"], "-", color="C0", label="ASM2 (our k, μ), < 20 Hz")
        ax.plot(d["x_from_support_m"], d["F_fe_N"], "--", color="C3", label="FEM (ours), band-limited < 20 Hz")
        ax.plot(d["x_asm2_m"], d["F_asm2_butterworth_N"], "-", lw=0.7, color="C9",
                label="ASM2, 20 Hz Butterworth (zero phase)")
        ax.plot(d["x_from_support_m"], d["F_fe_butterworth_N"], "--", lw=0.7, color="C1",
                label="FEM, 20 Hz Butterworth (zero phase)")
        ax.plot(d["x_asm2_m"], d["F_asm2_paper_values_N"], ":", lw=1, color="0.5", label="ASM2 (paper's k, μ)")
        ax.axhline(d["F_mean_N"], color="k", lw=0.5)
        ax.set_xlim(0, span)
        ax.set_xlabel(f"x from the support at {d['span_start_m']:g} m [m]")
        ax.set_ylabel("F [N]")
        ax.set_title(f"{v} km/h (corr. FE-ASM2 {d['correlation_fe_asm2']:.2f} band-limited, "
                     f"{d['correlation_fe_asm2_butterworth']:.2f} Butterworth)", fontsize=9)
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=8)
    fig.suptitle("Contact force over the last span of the window (paper Fig. 15)")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig16(path, f16):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.0), layout="constrained")
    d = f16["asm2_dense"]
    ax.plot(d["speed_kmh"], d["sigma_asm2_N"], "-", color="C0", label="ASM2 (our k, μ), < 20 Hz (Eq. 45)")
    ax.plot(d["speed_kmh"], d["sigma_asm2_butterworth_N"], "--", lw=0.8, color="C9",
            label="ASM2 (our k, μ), 20 Hz Butterworth")
    ax.plot(d["speed_kmh"], d["sigma_asm2_paper_values_N"], ":", color="0.4", label="ASM2 (paper's k, μ), < 20 Hz")
    v = np.asarray(f16["speed_kmh"], dtype=float)
    levels = sorted(f16["levels"].items(), key=lambda kv: kv[1]["share_of_F_m"])
    shades = plt.get_cmap("Reds")(np.linspace(0.45, 1.0, len(levels)))
    for (name, lv), c in zip(levels, shades):
        s = _arr(lv["sigma_fe_ideal_N"])
        ok = np.isfinite(s)
        ax.plot(v[ok], s[ok], "x--" if name == "100" else "o:", ms=5 if name == "100" else 3.5, color=c,
                lw=1.0, mfc="none", label=f"FEM (ours), < 20 Hz: {name} % F_m")
    ax.plot(v, _arr(f16["sigma_fe_butterworth_N"]), "+:", lw=0.8, color="C1",
            label="FEM (ours), 20 Hz Butterworth: 100 % F_m")
    ax.set_xlabel("v [km/h]")
    ax.set_ylabel(r"$\sigma$ [N]")
    ax.set_title("Standard deviation of the contact force vs speed (paper Fig. 16)\n"
                 "F_m = 0.00097 v² + 70 N (Eq. 41) and 70-90 % of it; FE over x = 455-1625 m;\n"
                 "ASM2 is linear: its σ is the same at every F_m", fontsize=9)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig18(path, f18, L_dense):
    plt, fig, axs = _grid(len(f18))
    for ax, (v, d) in zip(axs, f18.items()):
        ax.plot(L_dense, d["sigma_asm2_dense_N"], "-", color="C0", lw=1, label="ASM2 (our k, μ)")
        ax.plot(L_dense, d["sigma_asm2_paper_values_dense_N"], ":", color="0.5", lw=0.8,
                label="ASM2 (paper's k, μ)")
        ax.plot(d["separation_m"], _arr(d["sigma_fe_trailing_N"]), "x--", color="C3",
                label="FEM (ours, monolithic), < 20 Hz")
        ax.axhline(d["sigma_asm2_single_N"], color="C0", lw=0.5, ls="-.", label="ASM2 single pantograph")
        r = d["correlation_fe_asm2"]
        ax.set_title(f"{v} km/h" + ("" if r is None else f" (corr. FE-ASM2 at the FE points {r:.2f})"))
        ax.set_xlabel("L [m]")
        ax.set_ylabel(r"$\sigma_2$ [N]")
        ax.set_xlim(0, L_dense[-1])
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=7)
    fig.suptitle("Trailing pantograph: σ of the contact force (< 20 Hz) vs separation (paper Fig. 18)")
    fig.savefig(path, dpi=120)
    plt.close(fig)
