"""The static part's figures (Figs. 7, 8, 10-13): each draws one PNG from the numbers the
part computed."""
from __future__ import annotations

import numpy as np

import catenary_model as cm

from ...plots import pyplot
from .pieces import string_deflection
from .reference import PAPER

__all__ = ["plot_fig7", "plot_fig8", "plot_fig10", "plot_fig11", "plot_fig12", "plot_fig13"]


def plot_fig7(path, xs, kz, kz_mean, a, kz_asm2_seed, drop_x, span):
    plt = pyplot()
    lo, hi = PAPER["kz_band_N_per_m"]
    fig, ax = plt.subplots(figsize=(7, 4.2), layout="constrained")
    ax.axhspan(lo, hi, color="0.9", label=f"paper's range {lo:g}-{hi:g} N/m")
    ax.plot(xs - a, kz, color="C0", label="FE (ours)")
    ax.axhline(kz_mean, color="C0", ls="--", lw=1, label=f"FE mean {kz_mean:.1f} N/m = ASM2 (ours) 2√(kT)")
    ax.axhline(PAPER["kz_mean_N_per_m"], color="k", ls=":", lw=1.2,
               label=f"paper's FE mean {PAPER['kz_mean_N_per_m']:g} N/m")
    ax.axhline(kz_asm2_seed, color="C3", ls="-.", lw=0.8,
               label=f"ASM2 (paper's k) 2√(kT) = {kz_asm2_seed:.1f} N/m")
    for d in drop_x:
        ax.axvline(d - a, color="0.6", lw=0.5)
    ax.set_xlim(0, span)
    ax.set_ylim(2000, 3000)
    ax.set_xlabel("x from the steady arm [m] (grey: droppers)")
    ax.set_ylabel(r"$k_z$ [N/m]")
    ax.set_title("Vertical stiffness of the contact wire in a span (paper Fig. 7, Eqs. 31-32)")
    ax.legend(fontsize=7, loc="upper center")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig8(path, xc, w_fe, x_loads, labels, F, k, T, window):
    plt = pyplot()
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    for j, (x0, lab) in enumerate(zip(x_loads, labels)):
        sel = np.abs(xc - x0) <= window
        xr = xc[sel] - x0
        w_a = string_deflection(xc[sel], x0, F, k, T)
        i0 = int(np.argmin(np.abs(xc - x0)))
        c = f"C{j}"
        axs[0].plot(xr, 1e3 * w_fe[j, sel], color=c, label=f"FE, force at {lab}")
        axs[1].plot(xr, w_fe[j, sel] / w_fe[j, i0], color=c, ls="--", label=f"FE, force at {lab}")
        if j == 0:
            axs[0].plot(xr, 1e3 * w_a, color="k", lw=1, label="ASM2 (k from our mean k_z)")
            axs[1].plot(xr, w_a / w_a.max(), color="k", lw=1, label="ASM2")
    axs[0].set_ylabel(f"w [mm] under F = {F:g} N")
    axs[1].set_ylabel("w / w(load point)")
    axs[1].set_title("Adimensionalised (as paper Fig. 8)")
    axs[0].set_title("Static deflection of the contact wire (paper Fig. 8)")
    for ax in axs:
        ax.set_xlabel("x - x_load [m]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig10(path, x_rel, w_fe, w_asm2, lam, W_fe, W_asm2, lam_fe, lam_asm2, mu):
    plt = pyplot()
    fig, axs = plt.subplots(2, 1, figsize=(7, 6.5), layout="constrained")
    axs[0].plot(x_rel, 1e6 * w_fe, label="FE (ours)")
    axs[0].plot(x_rel, 1e6 * w_asm2, "--", lw=1, label=f"ASM2, μ = {mu:.4f} kg/m (our fit)")
    axs[0].set_xlabel("x - x_load [m]")
    axs[0].set_ylabel("Re w [µm/N], t = 0")
    axs[0].set_title("Contact wire under a unit harmonic force at mid-span, 10 Hz, v = 0 (Eq. 37)")
    axs[0].legend(fontsize=8)
    axs[1].plot(lam, 1e6 * W_fe, label=f"FE: max at {lam_fe:.2f} m")
    axs[1].plot(lam, 1e6 * W_asm2, "--", lw=1, label=f"ASM2: max at {lam_asm2:.2f} m")
    axs[1].axvline(PAPER["wavelength_10Hz_m"], color="k", ls=":",
                   label=f"paper's FE: {PAPER['wavelength_10Hz_m']:g} m")
    axs[1].set_xlabel(r"$\lambda$ [m]")
    axs[1].set_ylabel(r"$W_\lambda$ [µm/N]")
    axs[1].set_title("Windowed DFT, M = 7 cycles (paper Fig. 10, Eqs. 38-40)")
    axs[1].set_xlim(lam[0], 40)
    axs[1].legend(fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig11(path, f_hz, lam, params_fit, params_paper):
    plt = pyplot()
    f = np.linspace(f_hz.min(), f_hz.max(), 400)
    main = f_hz >= 10.0 - 1e-9
    fig, ax = plt.subplots(figsize=(7, 4.2), layout="constrained")
    ax.plot(f_hz[main], lam[main], "o", ms=4, color="C0", label="FE (ours)")
    ax.plot(f_hz[~main], lam[~main], "o", ms=4, mfc="none", color="C0", label="FE (ours), for 5-20 Hz fit")
    ax.plot(f, cm.wavelength_v0(2 * np.pi * f, params_fit), color="C1",
            label=f"ASM2, our fit μ = {params_fit.mu:.4f} kg/m (10-40 Hz)")
    ax.plot(f, cm.wavelength_v0(2 * np.pi * f, params_paper), "k:",
            label=f"ASM2, paper's μ = {params_paper.mu:g} kg/m, k = {params_paper.k:g} N/m²")
    ax.set_xlabel("Ω [Hz]")
    ax.set_ylabel(r"$\lambda_\Omega$ [m]")
    ax.set_title("Wavelength of the response to a harmonic force (paper Fig. 11, Table 1)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig12(path, x, z, x_back, z_back, drop_x, drop_T):
    plt = pyplot()
    lo, hi = PAPER["z0_band_m"]
    fig, axs = plt.subplots(2, 1, figsize=(7, 6), layout="constrained", sharex=True,
                            height_ratios=[2, 1])
    axs[0].axhspan(lo, hi, color="0.9", label=f"paper's range {lo:g}-{hi:g} m")
    axs[0].plot(x, z, color="C0", label="FE under gravity (ours)")
    axs[0].plot(x_back, z_back, "--", lw=1, color="C1",
                label="as ASM2 reads it (z0_profile.txt, harmonics 1-20)")
    axs[0].set_ylabel("z0 [m]")
    axs[0].set_ylim(lo - 0.004, hi + 0.004)
    axs[0].set_title("Contact-wire height along a span (paper Fig. 12)")
    axs[0].legend(fontsize=8)
    axs[1].bar(drop_x, drop_T, width=1.2, color="C2")
    axs[1].set_ylabel("dropper tension [N]")
    axs[1].set_xlabel("x from the steady arm [m]")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig13(path, n, amp, top, span):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2), layout="constrained")
    colors = ["C3" if v in top else "C0" for v in n]
    ax.bar(n, 1e3 * amp, color=colors)
    ax.set_xticks(n)
    ax.set_xlabel(f"harmonic number n (wavelength {span:g}/n m)")
    ax.set_ylabel(r"$|Z_n|$ [mm]")
    ax.set_title("Spectrum of the contact-wire height over a span (paper Fig. 13)")
    ax.text(0.98, 0.95, f"largest (red): {top[0]}, {top[1]}; paper: 7th and 8th\n"
            "(these amplitudes are ASM2's input Z_n, Eq. 26)",
            transform=ax.transAxes, ha="right", va="top", fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)
