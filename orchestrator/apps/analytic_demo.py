"""The analytic demo: the paper's Figs. 4, 9 and 17 from the closed form, plus a JSON summary."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import catenary_model as cm
from pantograph_model import LumpedPantograph

from ..plots import pyplot

__all__ = ["run_analytic_demo", "exact_trailing_minima"]


def exact_trailing_minima(omega: float, v: float, params, Hp, L_max: float = 100.0,
                          Z: complex = 1e-3) -> np.ndarray:
    """Local minima of the exact two-pantograph |F2(L)| (Eq. 25) on (0, L_max], refined to 1 mm."""
    from scipy.optimize import minimize_scalar

    L = np.arange(0.05, L_max, 0.02)
    F2 = np.abs(cm.double_contact_forces(Z, omega, v, L, params, Hp)[1])
    idx = np.where((F2[1:-1] < F2[:-2]) & (F2[1:-1] < F2[2:]))[0] + 1
    out = []
    for i in idx:
        res = minimize_scalar(
            lambda x: float(np.abs(cm.double_contact_forces(Z, omega, v, x, params, Hp)[1])),
            bounds=(L[i - 1], L[i + 1]), method="bounded", options={"xatol": 1e-4})
        out.append(res.x)
    return np.asarray(out)


def _fig4(ax, params, f_hz: float):
    v = np.linspace(0.5, 300.0, 600)
    p = cm.poles(2 * np.pi * f_hz, v, params)
    kap = p.kappa
    im = kap.imag
    below = np.nanmax(np.where(p.below, im, np.nan), axis=-1)
    above = np.where(p.above, im, np.nan)
    k2 = np.nanmin(above, axis=-1)
    k3 = np.nanmax(above, axis=-1)
    ax.plot(v, below, label=r"$k_1$ (Im < 0: ahead)")
    ax.plot(v, k2, label=r"$k_2$ (Im > 0: behind)")
    ax.plot(v, k3, label=r"$k_3$ (Im > 0: strongly damped)")
    vc = cm.critical_speed(params)
    ax.axvline(vc, color="k", ls=":", lw=1)
    ax.text(vc, 5.3, f" $v_c$ = {vc:.0f} m/s", fontsize=8)
    ax.axvline(350 / 3.6, color="grey", ls="--", lw=0.8)
    ax.text(350 / 3.6, 4.5, " 350 km/h", fontsize=8, color="grey")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_ylim(-6, 6)
    ax.set_xlabel("v [m/s]")
    ax.set_ylabel(r"Im $\kappa$ [1/m]")
    ax.set_title(f"ASM2 poles at {f_hz:g} Hz (paper Fig. 4)")
    ax.legend(fontsize=8, loc="lower left")


def _fig9(ax, params, mus):
    f = np.linspace(1.0, 40.0, 400)
    from dataclasses import replace
    for mu in mus:
        ax.plot(f, cm.wavelength_v0(2 * np.pi * f, replace(params, mu=mu)), label=f"μ = {mu:g} kg/m")
    ax.set_xlabel("Ω [Hz]")
    ax.set_ylabel(r"$\lambda_\Omega$ [m]")
    ax.set_ylim(0, 40)
    ax.set_title("Wavelength at v = 0 (paper Fig. 9)")
    ax.legend(fontsize=8)


def run_analytic_demo(out_dir: str | Path, params=cm.SEED_ASM2, pantograph=None) -> dict:
    """Write fig4_poles.png, fig9_wavelength.png, fig17_trailing_force.png and summary.json.

    Returns the summary dict.
    """
    plt = pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    Hp = LumpedPantograph(pantograph)
    f_hz, v_kmh = 10.0, 300.0
    omega, v = 2 * np.pi * f_hz, v_kmh / 3.6
    Z = 1e-3  # 1 mm harmonic height

    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    _fig4(ax, params, f_hz)
    fig.savefig(out / "fig4_poles.png", dpi=120)
    plt.close(fig)

    mus = [1.0, 1.2, params.mu, 1.8, 2.2]
    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    _fig9(ax, params, mus)
    fig.savefig(out / "fig9_wavelength.png", dpi=120)
    plt.close(fig)

    L = np.linspace(0.0, 80.0, 4001)
    exact = np.abs(cm.double_contact_forces(Z, omega, v, L, params, Hp)[1])
    approx = np.abs(cm.approximate_trailing_force(Z, omega, v, L, params, Hp))
    L_min = cm.optimal_separations(omega, v, params, Hp, L_max=80.0)
    L_exact = exact_trailing_minima(omega, v, params, Hp, L_max=80.0)
    single = float(np.abs(cm.single_contact_force(Z, omega, v, params, Hp)))
    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    ax.plot(L, exact, label="exact (Eq. 25)")
    ax.plot(L, approx, "--", label="approximation (Eq. 46)")
    ax.axhline(single, color="grey", lw=0.8, label="single pantograph")
    for x in L_min:
        ax.axvline(x, color="k", ls="-.", lw=0.8)
    ax.set_xlabel("L [m]")
    ax.set_ylabel(r"$|F_2|$ [N] for 1 mm height")
    ax.set_title(f"Trailing pantograph, {f_hz:g} Hz, {v_kmh:g} km/h (paper Fig. 17)")
    ax.legend(fontsize=8)
    fig.savefig(out / "fig17_trailing_force.png", dpi=120)
    plt.close(fig)

    pairs = [(float(a), float(L_exact[np.argmin(np.abs(L_exact - a))])) for a in L_min]
    p = cm.poles(omega, v, params)
    summary = {
        "parameters": params.to_dict(),
        "pantograph": Hp.params.to_dict(),
        "support_stiffness_from_kz_2538.7": cm.support_stiffness_from_vertical_stiffness(2538.7, params.T),
        "vertical_stiffness_N_per_m": cm.vertical_stiffness(params),
        "critical_speed_m_per_s": cm.critical_speed(params),
        "wavelength_10Hz_v0_m": float(cm.wavelength_v0(2 * np.pi * 10.0, params)),
        "poles_10Hz_300kmh": [[float(k.real), float(k.imag)] for k in p.kappa],
        "fig17": {
            "frequency_hz": f_hz, "speed_kmh": v_kmh, "height_amplitude_m": Z,
            "L_min_eq49_m": [float(x) for x in L_min],
            "exact_minima_m": [float(x) for x in L_exact],
            "max_gap_m": max(abs(a - b) for a, b in pairs) if pairs else None,
            "single_pantograph_force_N": single,
        },
        "figures": ["fig4_poles.png", "fig9_wavelength.png", "fig17_trailing_force.png"],
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary
