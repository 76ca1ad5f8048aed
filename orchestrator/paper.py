"""The seed paper's FE figures from our FE catenary, beside ASM2: ``pcosim paper --out DIR``.

The paper is made of *parts*; each writes its PNG figures into the output folder and
returns a JSON-ready dict of numbers, and :func:`write_paper` gathers them in
``paper.json``. The parts are registered in :data:`PARTS` (name -> function):

- ``static``: the static and harmonic (v = 0) results of Sec. 4 and the initial height of
  Sec. 5 -- Fig. 7 (vertical stiffness k_z along a span, Eqs. 31-32), Fig. 8 (static
  deflection under a point force), Figs. 10-11 and Table 1 (dominant wavelength of the
  harmonic response and the fitted linear density, Eqs. 33-40), the ASM1 critical speed
  (Sec. 3.3) and Figs. 12-13 (contact-wire height under gravity and its spectrum).
- ``dynamic``: sigma of the contact force vs speed (Fig. 16) with the harmonics and the
  low-passed history over a span (Figs. 14-15) at 200-350 km/h from FE co-simulations of
  ``scenarios/fe_single.toml``, and the trailing pantograph's sigma vs separation (Fig. 18)
  from the monolithic FE solver, beside ASM2's closed form with our fitted k and mu (the static
  part's) and with the paper's values. The FE runs go to a pool of worker processes.

Every part's dict holds ``figures`` (file names), ``checks`` (rows of quantity, ours,
paper, target, pass; the command line prints them) and its numbers per figure. SI units
throughout (m, N, kg, s; frequencies in Hz where the key says so).
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np
import scipy.sparse.linalg as spla

import catenary_model as cm
from catenary_model.fe_model import DEFAULT_MESH_SIZE

from .stats import harmonics_of_record

__all__ = ["PAPER", "PARTS", "DYNAMIC", "paper_static", "paper_dynamic", "write_paper", "mean_force",
           "harmonics_of_record", "asm2_fit", "cosim_case", "monolithic_case", "run_cases", "middle_span_nodes",
           "span_mean", "string_deflection", "fe_point_deflection", "wavelength_sweep",
           "fit_ranges", "height_spectrum", "largest_harmonics", "check_row"]

#: The paper's values (Sec. 3.3, Sec. 4, Figs. 7-13, Table 1) and our targets
#: (/work/shared/reference/catenary_seed.md).
PAPER = {
    "kz_mean_N_per_m": 2538.7,  # Sec. 4.1
    "kz_band_N_per_m": (2200.0, 2800.0),  # Fig. 7
    "kz_mean_rel_tol": 0.02,
    "wavelength_10Hz_m": 14.52,  # Fig. 10
    "wavelength_rel_tol": 0.03,
    "mu_fit_kg_per_m": {"10-40": 1.4735, "5-20": 1.4652, "10-20": 1.4790},  # Table 1
    "mu_rel_tol": 0.03,
    "critical_speed_m_per_s": 146.0,  # Sec. 3.3 ("about 146 m/s")
    "critical_speed_rel_tol": 0.03,
    "z0_band_m": (5.292, 5.302),  # Fig. 12
    "largest_harmonics": (7, 8),  # Fig. 13
}

SPAN_LENGTH = 65.0  # [m], the seed line
FIT_RANGES_HZ = {"10-40": (10.0, 40.0), "5-20": (5.0, 20.0), "10-20": (10.0, 20.0)}  # Table 1
MESH_SIZE_RANGE = (0.0, 5.0)  # (exclusive, inclusive) [m]


# --------------------------------------------------------------------------- pure pieces

def middle_span_nodes(model) -> tuple[float, np.ndarray]:
    """Start x [m] of the middle span (``config.span_index``) and the contact-wire nodes in
    it, both supports included."""
    a = float(model.config.support_x[model.config.span_index])
    xc = model.x_contact
    return a, xc[(xc >= a - 1e-9) & (xc <= a + SPAN_LENGTH + 1e-9)]


def span_mean(x: np.ndarray, y: np.ndarray, length: float = SPAN_LENGTH) -> float:
    """Mean over a span by the trapezoid rule, integral(y dx) / length (Fig. 7's mean)."""
    return float(np.trapezoid(y, x) / length)


def string_deflection(x, x0: float, F: float, k: float, T: float) -> np.ndarray:
    """Static deflection [m] of a tensioned string on an elastic foundation under a point
    force F at x0: w = F / (2 sqrt(k T)) exp(-sqrt(k/T) |x - x0|) (ASM2 at v = 0, Omega = 0;
    its value under the load is F / k_z, Eq. 31)."""
    x = np.asarray(x, dtype=float)
    return F / (2.0 * math.sqrt(k * T)) * np.exp(-math.sqrt(k / T) * np.abs(x - x0))


def fe_point_deflection(model, x_loads, F: float) -> np.ndarray:
    """Static contact-wire deflection [m] at every contact-wire node for a point force F [N]
    at each contact-wire node x_loads: K u = f (all droppers in tension, as in Fig. 8);
    shape (len(x_loads), n_nodes), 0 at the anchors."""
    xc = model.x_contact
    idx = [int(np.argmin(np.abs(xc - x0))) for x0 in np.atleast_1d(x_loads)]
    rhs = np.zeros((model.n_dof, len(idx)))
    for j, i in enumerate(idx):
        d = model.contact_dof[i]
        if d < 0:
            raise cm.ParameterError(f"fe_point_deflection: x = {xc[i]:g} m is an anchor (a fixed node)")
        rhs[d, j] = F
    u = spla.splu(model.K.tocsc()).solve(rhs)
    dof = model.contact_dof
    return np.where(dof[None, :] >= 0, u[np.maximum(dof, 0), :].T, 0.0)


def wavelength_sweep(model, f_hz, progress: bool = True) -> np.ndarray:
    """Dominant wavelength [m] of the FE response to a unit harmonic force at mid-span of the
    middle span (v = 0) at each frequency f_hz [Hz] (Eqs. 37-40, Fig. 11)."""
    from tqdm import tqdm

    from catenary_model.fe_harmonic import dominant_wavelength

    f_hz = np.asarray(f_hz, dtype=float)
    out = np.empty(f_hz.size)
    for j, f in enumerate(tqdm(f_hz, desc="wavelength sweep", unit="freq", disable=not progress,
                               leave=False)):
        out[j] = dominant_wavelength(model, 2 * np.pi * f)[0]
    return out


def fit_ranges(f_hz, lam, params, ranges=FIT_RANGES_HZ) -> dict:
    """Least-squares mu [kg/m] of ASM2's lambda_Omega (Eq. 36) to the FE wavelengths over each
    frequency range (Table 1): {name: {"mu": ..., "rms_m": ..., "n": ...}}."""
    f_hz, lam = np.asarray(f_hz, dtype=float), np.asarray(lam, dtype=float)
    out = {}
    for name, (lo, hi) in ranges.items():
        sel = (f_hz >= lo - 1e-9) & (f_hz <= hi + 1e-9)
        mu, rms = cm.fit_density(2 * np.pi * f_hz[sel], lam[sel], params)
        out[name] = {"mu_kg_per_m": mu, "rms_m": rms, "n_frequencies": int(sel.sum())}
    return out


def height_spectrum(profile: cm.HeightProfile, n_max: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Harmonic numbers 1..n_max and amplitudes |Z_n| [m] of the span-periodic height (Eq. 26,
    Fig. 13)."""
    n, _, Z = profile.harmonics(n_max)
    return n, np.abs(Z)


def largest_harmonics(n: np.ndarray, amp: np.ndarray, count: int = 2) -> list[int]:
    """The ``count`` harmonic numbers of largest amplitude, largest first."""
    return [int(v) for v in n[np.argsort(amp)[::-1][:count]]]


def check_row(quantity: str, ours, paper, target: str, ok, unit: str = "") -> dict:
    """One row of the comparison table (ours vs the paper and the target); ``ok`` is None for
    a value compared with the paper that has no target."""
    return {"quantity": quantity, "ours": ours, "paper": paper, "target": target,
            "pass": None if ok is None else bool(ok), "unit": unit}


def _rel_ok(value: float, ref: float, tol: float) -> bool:
    return bool(abs(value / ref - 1.0) <= tol)


def _check_mesh_size(mesh_size: float) -> float:
    lo, hi = MESH_SIZE_RANGE
    m = float(mesh_size)
    if not (math.isfinite(m) and lo < m <= hi):
        raise cm.ParameterError(f"mesh_size must be in ({lo:g}, {hi:g}] m (got {m:g})")
    return m


# --------------------------------------------------------------------------- figures

def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _fig7(path, xs, kz, kz_mean, a, kz_asm2_seed, drop_x):
    plt = _plt()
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
    ax.set_xlim(0, SPAN_LENGTH)
    ax.set_ylim(2000, 3000)
    ax.set_xlabel("x from the steady arm [m] (grey: droppers)")
    ax.set_ylabel(r"$k_z$ [N/m]")
    ax.set_title("Vertical stiffness of the contact wire in a span (paper Fig. 7, Eqs. 31-32)")
    ax.legend(fontsize=7, loc="upper center")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _fig8(path, xc, w_fe, x_loads, labels, F, k, T, window):
    plt = _plt()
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


def _fig10(path, x_rel, w_fe, w_asm2, lam, W_fe, W_asm2, lam_fe, lam_asm2, mu):
    plt = _plt()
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


def _fig11(path, f_hz, lam, params_fit, params_paper):
    plt = _plt()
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


def _fig12(path, x, z, x_back, z_back, drop_x, drop_T):
    plt = _plt()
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


def _fig13(path, n, amp, top):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.2), layout="constrained")
    colors = ["C3" if v in top else "C0" for v in n]
    ax.bar(n, 1e3 * amp, color=colors)
    ax.set_xticks(n)
    ax.set_xlabel("harmonic number n (wavelength 65/n m)")
    ax.set_ylabel(r"$|Z_n|$ [mm]")
    ax.set_title("Spectrum of the contact-wire height over a span (paper Fig. 13)")
    ax.text(0.98, 0.95, f"largest (red): {top[0]}, {top[1]}; paper: 7th and 8th\n"
            "(these amplitudes are ASM2's input Z_n, Eq. 26)",
            transform=ax.transAxes, ha="right", va="top", fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)


# --------------------------------------------------------------------------- the static part

def paper_static(out_dir, mesh_size: float = DEFAULT_MESH_SIZE, progress: bool = True, model=None,
                 force: float = 100.0, **_) -> dict:
    """The paper's static and v = 0 harmonic figures from our FE model of the seed line.

    Writes fig7_stiffness.png, fig8_static_deflection.png, fig10_wavelength_10Hz.png,
    fig11_wavelength_vs_frequency.png, fig12_height.png, fig13_height_spectrum.png and
    z0_profile.txt (the format of :func:`catenary_model.write_profile`, readable by the closed
    form and the CatenaryASM2 FMU as ``z0_file``) into ``out_dir``. ``model``: an assembled
    FE model of the seed design to reuse (else built with ``mesh_size`` [m]); ``force``: the
    static point force of Fig. 8 [N]; other keywords (the dynamic part's options) are ignored.
    Returns the numbers (JSON-ready).
    """
    from catenary_model.design import load_design
    from catenary_model.fe_harmonic import contact_field, dominant_wavelength, harmonic_response, windowed_dft
    from catenary_model.fe_model import assemble, vertical_stiffness

    mesh_size = _check_mesh_size(mesh_size)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    timings = {}
    if model is None:
        model = assemble(load_design("seed"), mesh_size)
    timings["assemble_s"] = time.perf_counter() - t0
    conf = model.config
    T = model.design.contact_wire.T
    a, xs = middle_span_nodes(model)
    in_span = (conf.dropper_x > a) & (conf.dropper_x < a + SPAN_LENGTH)
    drop_x = conf.dropper_x[in_span]
    res: dict = {"settings": {"design": "seed", "mesh_size_m": mesh_size, "n_dof": int(model.n_dof),
                              "span_start_m": a, "span_length_m": SPAN_LENGTH, "tension_N": T}}
    checks = []

    # Fig. 7: k_z along the span, its mean, k by Eq. 32
    t = time.perf_counter()
    kz = vertical_stiffness(model, xs)
    kz_mean = span_mean(xs, kz)
    k = cm.support_stiffness_from_vertical_stiffness(kz_mean, T)
    lo, hi = PAPER["kz_band_N_per_m"]
    kz_ref = PAPER["kz_mean_N_per_m"]
    ok_mean = _rel_ok(kz_mean, kz_ref, PAPER["kz_mean_rel_tol"])
    ok_band = bool(kz.min() >= lo and kz.max() <= hi)
    kz_seed = cm.vertical_stiffness(cm.SEED_ASM2)
    res["fig7"] = {
        "kz_mean_N_per_m": kz_mean, "kz_min_N_per_m": float(kz.min()), "kz_max_N_per_m": float(kz.max()),
        "kz_min_at_m": float(xs[np.argmin(kz)] - a), "kz_max_at_m": float(xs[np.argmax(kz)] - a),
        "k_N_per_m2": k, "asm2_kz_ours_N_per_m": cm.vertical_stiffness(replace(cm.SEED_ASM2, k=k)),
        "asm2_kz_paper_k_N_per_m": kz_seed, "paper_k_N_per_m2": cm.SEED_ASM2.k,
        "target_kz_mean_N_per_m": kz_ref, "target_kz_mean_rel_tol": PAPER["kz_mean_rel_tol"],
        "target_kz_band_N_per_m": [lo, hi], "pass_kz_mean": ok_mean, "pass_kz_band": ok_band,
    }
    checks += [
        check_row("Fig 7 mean k_z", kz_mean, kz_ref, f"within 2 % of {kz_ref:g}", ok_mean, "N/m"),
        check_row("Fig 7 k_z min", float(kz.min()), lo, f">= {lo:g}", kz.min() >= lo, "N/m"),
        check_row("Fig 7 k_z max", float(kz.max()), hi, f"<= {hi:g}", kz.max() <= hi, "N/m"),
        check_row("Eq 32 k = k_z^2/(4T)", k, cm.SEED_ASM2.k, "none (follows k_z)", None, "N/m^2"),
    ]
    _fig7(out / "fig7_stiffness.png", xs, kz, kz_mean, a, kz_seed, drop_x)
    timings["fig7_s"] = time.perf_counter() - t

    # Fig. 8: static deflection under a point force at mid-span and at the steady arm
    t = time.perf_counter()
    xc = model.x_contact
    x_loads = [float(xc[np.argmin(np.abs(xc - (a + SPAN_LENGTH / 2)))]), a]
    w_fe = fe_point_deflection(model, x_loads, force)
    fig8 = {"force_N": force, "asm2_k_N_per_m2": k, "asm2_w0_m": force / (2 * math.sqrt(k * T))}
    for j, (x0, name) in enumerate(zip(x_loads, ("mid_span", "steady_arm"))):
        i0 = int(np.argmin(np.abs(xc - x0)))
        sel = np.abs(xc - x0) <= 2 * SPAN_LENGTH
        w_a = string_deflection(xc[sel], x0, force, k, T)
        fig8[name] = {"x_load_m": x0, "w0_fe_m": float(w_fe[j, i0]),
                      "kz_fe_N_per_m": force / float(w_fe[j, i0]),
                      "rms_normalised_difference": float(np.sqrt(np.mean(
                          (w_fe[j, sel] / w_fe[j, i0] - w_a / w_a.max()) ** 2)))}
    res["fig8"] = fig8
    _fig8(out / "fig8_static_deflection.png", xc, w_fe, x_loads, ("mid-span", "steady arm"),
          force, k, T, 2 * SPAN_LENGTH)
    timings["fig8_s"] = time.perf_counter() - t

    # Figs. 10-11, Table 1: dominant wavelength and the fitted mu; ASM1 critical speed
    t = time.perf_counter()
    f_hz = np.arange(5.0, 40.0 + 1e-9, 1.0)
    lam = wavelength_sweep(model, f_hz, progress)
    timings["wavelength_sweep_s"] = time.perf_counter() - t
    timings["wavelength_per_frequency_s"] = timings["wavelength_sweep_s"] / f_hz.size
    p_k = replace(cm.SEED_ASM2, k=k)
    fits = fit_ranges(f_hz, lam, p_k)
    p_fit = replace(p_k, mu=fits["10-40"]["mu_kg_per_m"])
    omega10 = 2 * np.pi * 10.0
    x_mid = x_loads[0]
    lam10, lam_grid, W_fe = dominant_wavelength(model, omega10)
    u = harmonic_response(model, x_mid, omega10)
    dx = 0.05
    x_rel = np.arange(-2 * SPAN_LENGTH, 2 * SPAN_LENGTH + dx / 2, dx)
    w10 = contact_field(model, u, x_mid + x_rel).real
    w10_asm2 = cm.displacement(x_rel, omega10, 0.0, p_fit).real
    behind = dx * np.arange(1, int(np.ceil(7 * lam_grid.max() / dx)) + 2)
    W_asm2 = windowed_dft(cm.displacement(behind, omega10, 0.0, p_fit).real, dx, lam_grid)
    lam10_asm2_dft = float(lam_grid[np.nanargmax(W_asm2)])
    lam_ref = PAPER["wavelength_10Hz_m"]
    ok_lam = _rel_ok(lam10, lam_ref, PAPER["wavelength_rel_tol"])
    res["fig10"] = {
        "frequency_hz": 10.0, "x_load_m": x_mid, "wavelength_fe_m": lam10,
        "wavelength_asm2_eq36_m": float(cm.wavelength_v0(omega10, p_fit)),
        "wavelength_asm2_dft_m": lam10_asm2_dft,
        "wavelength_asm2_paper_values_m": float(cm.wavelength_v0(omega10, cm.SEED_ASM2)),
        "target_m": lam_ref, "target_rel_tol": PAPER["wavelength_rel_tol"], "pass": ok_lam,
    }
    _fig10(out / "fig10_wavelength_10Hz.png", x_rel, w10, w10_asm2, lam_grid, W_fe, W_asm2,
           lam10, lam10_asm2_dft, p_fit.mu)
    mu_ref = PAPER["mu_fit_kg_per_m"]
    tol = PAPER["mu_rel_tol"]
    res["fig11"] = {"frequency_hz": f_hz.tolist(), "wavelength_fe_m": lam.tolist(),
                    "wavelength_asm2_fit_m": cm.wavelength_v0(2 * np.pi * f_hz, p_fit).tolist(),
                    "asm2_k_N_per_m2": k}
    res["table1"] = {name: {**fit, "paper_kg_per_m": mu_ref[name],
                            "rel_difference": fit["mu_kg_per_m"] / mu_ref[name] - 1.0,
                            "within_rel_tol": _rel_ok(fit["mu_kg_per_m"], mu_ref[name], tol)}
                     for name, fit in fits.items()}
    res["table1"]["target_range_hz"] = "10-40"  # the only range with a target
    res["table1"]["pass"] = res["table1"]["10-40"]["within_rel_tol"]
    res["table1"]["target_rel_tol"] = tol
    vc = cm.critical_speed(p_fit)
    vc_ref = PAPER["critical_speed_m_per_s"]
    ok_vc = _rel_ok(vc, vc_ref, PAPER["critical_speed_rel_tol"])
    res["critical_speed"] = {"asm1_vc_m_per_s": vc, "asm1_vc_km_per_h": 3.6 * vc,
                             "mu_kg_per_m": p_fit.mu, "T_N": T, "paper_m_per_s": vc_ref,
                             "target_rel_tol": PAPER["critical_speed_rel_tol"], "pass": ok_vc}
    checks.append(check_row("Fig 10 lambda(10 Hz)", lam10, lam_ref, f"within 3 % of {lam_ref:g}", ok_lam, "m"))
    for name in FIT_RANGES_HZ:  # the targets hold the 10-40 Hz fit only; the others are compared
        has_target = name == "10-40"
        checks.append(check_row(f"Table 1 mu ({name} Hz)", fits[name]["mu_kg_per_m"], mu_ref[name],
                                f"within 3 % of {mu_ref[name]:g}" if has_target else "none (paper only)",
                                res["table1"]["pass"] if has_target else None, "kg/m"))
    checks.append(check_row("Sec 3.3 v_c = sqrt(T/mu)", vc, vc_ref, f"within 3 % of {vc_ref:g}", ok_vc, "m/s"))
    _fig11(out / "fig11_wavelength_vs_frequency.png", f_hz, lam, p_fit, cm.SEED_ASM2)
    timings["fig10_11_s"] = time.perf_counter() - t

    # Figs. 12-13: height under gravity over the middle span and its spectrum
    t = time.perf_counter()
    profile = conf.z0_profile()
    prof_path = cm.write_profile(out / "z0_profile.txt", profile,
                                 comment=f"seed line, FE contact-wire height under gravity over span "
                                         f"{conf.span_index} (from x = {a:g} m), mesh {mesh_size:g} m")
    back = cm.read_profile(prof_path)
    x_fine = np.linspace(0.0, SPAN_LENGTH, 6501)
    z_fine = conf.contact_height(a + x_fine)
    z_back = back.evaluate(x_fine, n_max=20)
    n, amp = height_spectrum(profile, 20)
    top = largest_harmonics(n, amp, 2)
    zlo, zhi = PAPER["z0_band_m"]
    ok_z = bool(z_fine.min() >= zlo and z_fine.max() <= zhi)
    ok_top = sorted(top) == sorted(PAPER["largest_harmonics"])
    d_len = conf.dropper_length[in_span]
    d_T = conf.dropper_tension[in_span]
    res["fig12"] = {"z0_min_m": float(z_fine.min()), "z0_max_m": float(z_fine.max()),
                    "z0_mean_m": profile.mean, "target_band_m": [zlo, zhi], "pass": ok_z,
                    "profile_file": prof_path.name, "profile_samples": int(profile.z.size),
                    "dropper_x_from_support_m": (drop_x - a).tolist(),
                    "dropper_length_m": d_len.tolist(), "dropper_tension_N": d_T.tolist(),
                    "min_dropper_tension_N": float(d_T.min()),
                    "min_dropper_tension_line_N": float(conf.dropper_tension.min()),
                    "pass_droppers_in_tension": bool(d_T.min() > 0 and conf.dropper_tension.min() > 0)}
    res["fig13"] = {"harmonic": n.tolist(), "amplitude_m": amp.tolist(), "largest": top,
                    "paper_largest": list(PAPER["largest_harmonics"]), "pass": ok_top}
    checks += [
        check_row("Fig 12 z0 min", float(z_fine.min()), zlo, f">= {zlo:g}", z_fine.min() >= zlo, "m"),
        check_row("Fig 12 z0 max", float(z_fine.max()), zhi, f"<= {zhi:g}", z_fine.max() <= zhi, "m"),
        check_row("Fig 12 min dropper tension", float(conf.dropper_tension.min()), None, "> 0",
                  res["fig12"]["pass_droppers_in_tension"], "N"),
        check_row("Fig 13 largest harmonics", top, [7, 8], "7 and 8", ok_top),
    ]
    _fig12(out / "fig12_height.png", x_fine, z_fine, x_fine, z_back, drop_x - a, d_T)
    _fig13(out / "fig13_height_spectrum.png", n, amp, top)
    timings["fig12_13_s"] = time.perf_counter() - t

    timings["total_s"] = time.perf_counter() - t0
    res["timings"] = timings
    res["checks"] = checks
    res["figures"] = ["fig7_stiffness.png", "fig8_static_deflection.png", "fig10_wavelength_10Hz.png",
                      "fig11_wavelength_vs_frequency.png", "fig12_height.png", "fig13_height_spectrum.png"]
    res["files"] = [prof_path.name]
    res["pass"] = all(c["pass"] for c in checks if c["pass"] is not None)
    return _jsonable(res)


def _jsonable(obj):
    """numpy scalars and arrays to plain Python, for json.dumps."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    return obj


# --------------------------------------------------------------------------- the dynamic part

#: Settings of the dynamic part (Figs. 14-16 and 18). Positions along the seed line [m] (its
#: supports are at multiples of 65 m from x = 0; 30 spans, anchored at 0 and 1950 m).
DYNAMIC = {
    "speeds_kmh": tuple(range(200, 351, 10)),  # Fig. 16
    "detail_speeds_kmh": (200, 250, 300, 350),  # Figs. 14, 15 and 18
    "separations_m": tuple(float(L) for L in range(10, 201, 10)),  # Fig. 18, FE
    "asm2_separations_m": (5.0, 200.0, 0.5),  # Fig. 18, closed form: first, last, step
    "quick_speeds_kmh": (200, 300, 350),  # --quick (tests): the same code paths, fewer runs
    "quick_separations_m": (20.0, 60.0),
    "quick_separation_speeds_kmh": (300, 350),  # --quick: Fig. 18 at these only
    "x_start_m": 130.0,  # the (trailing) pantograph's start: the start of span 3
    "x_end_m": 1820.0,  # where the (leading) pantograph stops: the end of span 28
    "window_m": (455.0, 1625.0),  # evaluated positions: spans 8-25, 18 whole spans
    "dt_s": 1e-3,  # the paper's HHT step, also the communication step
    "lowpass_hz": 20.0,  # EN 50317
    "record_decimation": 4,  # the records kept for Fig. 15 / paper.json: every 4th step
}
SCENARIO = "scenarios/fe_single.toml"  # the co-simulation of Figs. 14-16 (relative to the repo)
JOBS_RANGE = (1, 64)


def mean_force(v_kmh):
    """The largest mean contact force allowed, F_m = 0.00097 v^2 + 70 [N], v in km/h (Eq. 41)."""
    return 0.00097 * np.asarray(v_kmh, dtype=float) ** 2 + 70.0


def asm2_fit(model, progress: bool = True) -> dict:
    """ASM2's k and mu fitted to the FE model exactly as the static part does: k from the mean
    k_z over the middle span (Eqs. 31-32), mu by least squares on the FE wavelengths 10-40 Hz
    every 1 Hz (Table 1)."""
    from catenary_model.fe_model import vertical_stiffness

    T = model.design.contact_wire.T
    _, xs = middle_span_nodes(model)
    kz_mean = span_mean(xs, vertical_stiffness(model, xs))
    k = cm.support_stiffness_from_vertical_stiffness(kz_mean, T)
    lo, hi = FIT_RANGES_HZ["10-40"]
    f_hz = np.arange(lo, hi + 1e-9, 1.0)
    lam = wavelength_sweep(model, f_hz, progress)
    fit = fit_ranges(f_hz, lam, replace(cm.SEED_ASM2, k=k), {"10-40": (lo, hi)})["10-40"]
    return {"kz_mean_N_per_m": kz_mean, "k_N_per_m2": k, "mu_kg_per_m": fit["mu_kg_per_m"]}


def _check_jobs(jobs) -> int:
    lo, hi = JOBS_RANGE
    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)) or not lo <= jobs <= hi:
        raise cm.ParameterError(f"jobs must be an integer in [{lo}, {hi}] (got {jobs!r})")
    return int(jobs)


def _pearson(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.size < 3 or a.std() == 0 or b.std() == 0:
        return None
    return float(np.corrcoef(a, b)[0, 1])


# ---- the runs (each in a worker process; module-level so that they can be pickled)

_WORKER_MODELS: dict = {}  # mesh size -> assembled FE model of the seed line, per worker process


def _worker_model(mesh: float):
    if mesh not in _WORKER_MODELS:
        from catenary_model.design import load_design
        from catenary_model.fe_model import assemble
        _WORKER_MODELS[mesh] = assemble(load_design("seed"), mesh)
    return _WORKER_MODELS[mesh]


def cosim_case(v_kmh: float, mesh: float, build_dir, harmonics=None) -> dict:
    """One co-simulation of ``scenarios/fe_single.toml`` (CatenaryFE + Pantograph3Mass FMUs,
    iterative coupling) at v_kmh with F_m of Eq. 41 on the catenary and as the pantograph's
    uplift, from x = 130 m to 1820 m, evaluated over x in [455, 1625] m. With ``harmonics``
    (span harmonic numbers) also the FE force's harmonics over the window (full rate) and its
    20 Hz low-passed record there (every ``record_decimation``-th step)."""
    from .build import REPO_ROOT
    from .run import run_scenario
    from .stats import lowpass
    from .system import load_scenario

    t_wall = time.perf_counter()
    D = DYNAMIC
    v, Fm, dt = v_kmh / 3.6, float(mean_force(v_kmh)), D["dt_s"]
    x0, x1 = D["x_start_m"], D["x_end_m"]
    a, b = D["window_m"]
    n_steps = int(round((x1 - x0) / v / dt))
    stop = round(n_steps * dt, 9)
    sc = load_scenario(REPO_ROOT / SCENARIO)
    sc = sc.with_parameters({"catenary.speed": v, "catenary.F_mean": Fm, "pantograph.F_static": Fm,
                             "catenary.x_start": x0, "catenary.mesh_size": mesh})
    sc = sc.with_run(stop_time=stop, step=dt)
    sc = replace(sc, evaluation=replace(sc.evaluation, start=(a - x0) / v, end=(b - x0) / v,
                                        lowpass_hz=D["lowpass_hz"]))
    res = run_scenario(sc, build_dir=build_dir, progress=False, write_plots=False)
    st = res.statistics["pantograph"]
    summ = res.summary
    out = {"kind": "cosim", "v_kmh": float(v_kmh), "F_mean_N": Fm, "status": res.outcome.status,
           "message": res.outcome.message, "steps": int(res.outcome.steps),
           "simulated_s": float(res.time[-1]) if res.time.size else 0.0, "stop_time_s": stop,
           "window_s": [sc.evaluation.start, sc.evaluation.end],
           "algorithm": summ["settings"]["algorithm"], "tolerance": summ["settings"]["tolerance"],
           "iterations_per_step": summ["iterations_per_step"],
           "run_wall_s": float(res.outcome.wall_time), "setup_s": float(summ["setup_time_s"])}
    for key in ("std", "mean", "max", "min", "contact_loss_pct", "uplift_max_m", "window_check"):
        out[key] = st.get(key)
    if harmonics is not None and res.time.size > 8:
        t, x, F = res.time, res.data["catenary.x_1"], res.data["pantograph.F_contact"]
        sel = (x >= a) & (x <= b)
        Fn, F0 = harmonics_of_record(x[sel], F[sel], SPAN_LENGTH, harmonics)
        dec = D["record_decimation"]
        out["harmonics"] = {"n": [int(k) for k in harmonics], "F_n": Fn, "mean_N": float(F0)}
        out["record"] = {"x": x[sel][::dec].copy(), "F_lp": lowpass(t, F, D["lowpass_hz"])[sel][::dec].copy(),
                         "decimation": dec}
        out["x_speed_check_m"] = float(np.max(np.abs(x - (x0 + v * t))))  # x_1 = x_start + v t
    out["wall_s"] = time.perf_counter() - t_wall
    return out


def monolithic_case(v_kmh: float, L: float, mesh: float) -> dict:
    """Two pantographs L apart on the FE seed line, the in-process monolithic solver
    (:class:`catenary_model.fe_monolithic.FEMonolithic`, HHT, 1 ms): the trailing one from
    x = 130 m, the leading one from 130 + L m until it reaches 1820 m; the trailing one's
    sigma of the 20 Hz low-passed force over its positions in [455, min(1625, 1820 - L)] m
    (and the leading one's over [455, 1625] m)."""
    from catenary_model.fe_monolithic import FEMonolithic
    from pantograph_model import PantographParameters

    from .stats import lowpass

    t_wall = time.perf_counter()
    D = DYNAMIC
    v, Fm, dt = v_kmh / 3.6, float(mean_force(v_kmh)), D["dt_s"]
    x0, x1 = D["x_start_m"], D["x_end_m"]
    a, b = D["window_m"]
    model = _worker_model(mesh)
    t_model = time.perf_counter() - t_wall
    S = FEMonolithic(model, PantographParameters(F_static=Fm), h=dt, v=v, x0=x0, offsets=(L, 0.0))
    n = int(round((x1 - x0 - L) / v / dt))
    F = np.empty((n + 1, 2))
    F[0] = S.contact_forces
    t_steps = time.perf_counter()
    for i in range(1, n + 1):
        F[i] = S.step(dt)[:2]
    t_steps = time.perf_counter() - t_steps
    t = dt * np.arange(n + 1)
    x_tr = x0 + v * t
    x_le = x_tr + L
    pos = S.positions()
    hi = min(b, x1 - L)
    lp = D["lowpass_hz"]
    Ft, Fl = lowpass(t, F[:, 1], lp), lowpass(t, F[:, 0], lp)
    st, sl = (x_tr >= a) & (x_tr <= hi), (x_le >= a) & (x_le <= b)
    return {"kind": "monolithic", "v_kmh": float(v_kmh), "L_m": float(L), "F_mean_N": Fm, "status": "completed",
            "steps": n, "simulated_s": float(t[-1]), "window_trailing_m": [a, hi],
            "sigma_trailing_N": float(Ft[st].std()), "mean_trailing_N": float(Ft[st].mean()),
            "contact_loss_trailing_pct": float(100.0 * np.mean(F[st, 1] <= 0.0)),
            "sigma_leading_N": float(Fl[sl].std()), "mean_leading_N": float(Fl[sl].mean()),
            "contact_loss_leading_pct": float(100.0 * np.mean(F[sl, 0] <= 0.0)),
            "position_check_m": float(max(abs(pos[0] - x_le[-1]), abs(pos[1] - x_tr[-1]))),
            "model_s": t_model, "ms_per_step": 1e3 * t_steps / max(n, 1),
            "wall_s": time.perf_counter() - t_wall}


def _run_case(case: dict) -> dict:
    kw = {k: v for k, v in case.items() if k not in ("kind", "cost")}
    return (cosim_case if case["kind"] == "cosim" else monolithic_case)(**kw)


def _label(case: dict) -> str:
    if case["kind"] == "cosim":
        return f"co-sim {case['v_kmh']:g} km/h"
    return f"monolithic {case['v_kmh']:g} km/h L={case['L']:g} m"


def run_cases(cases: list[dict], jobs: int = 2, progress: bool = True) -> list[dict]:
    """Run the cases ({"kind": "cosim" | "monolithic", the arguments of :func:`cosim_case` or
    :func:`monolithic_case`, "cost": an estimate}) in a pool of ``jobs`` processes (spawned:
    every worker imports the models and loads its FMUs itself), the costliest first, with a
    progress bar over the completed runs on stderr. A run that raises gives
    {"status": "error", "message": ...}. Results in the order of ``cases``."""
    import multiprocessing as mp
    import sys
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from tqdm import tqdm

    order = sorted(range(len(cases)), key=lambda i: -cases[i].get("cost", 0.0))
    out: list = [None] * len(cases)
    bar = tqdm(total=len(cases), desc="paper, dynamic runs", unit="run", file=sys.stderr,
               disable=not progress, dynamic_ncols=True)
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn"))
    try:
        futures = {pool.submit(_run_case, cases[i]): i for i in order}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                out[i] = fut.result()
            except Exception as exc:  # noqa: BLE001 -- reported in paper.json, the others go on
                out[i] = {"kind": cases[i]["kind"], "status": "error",
                          "message": f"{type(exc).__name__}: {exc}".splitlines()[0]}
            bar.set_postfix_str(f"{_label(cases[i])}: {out[i].get('wall_s', 0.0):.0f} s", refresh=False)
            bar.update(1)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    finally:
        bar.close()
    pool.shutdown(wait=True)
    return out


# ---- the dynamic figures

def _grid(n):
    plt = _plt()
    ncols = 2 if n > 1 else 1
    nrows = (n + ncols - 1) // ncols
    fig, axs = plt.subplots(nrows, ncols, figsize=(11, 3.6 * nrows), layout="constrained", squeeze=False)
    axs = axs.ravel()
    for ax in axs[n:]:
        ax.set_visible(False)
    return plt, fig, axs


def _fig14(path, f14):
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
        ax.set_title(f"{v} km/h, F_m = {d['F_mean_N']:.1f} N")
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=8)
    fig.suptitle("Contact force in the frequency domain, span harmonics below 20 Hz (paper Fig. 14)")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _fig15(path, f15):
    plt, fig, axs = _grid(len(f15))
    for ax, (v, d) in zip(axs, f15.items()):
        ax.plot(d["x_asm2_m"], d["F_asm2_N"], "-", color="C0", label="ASM2 (our k, μ)")
        ax.plot(d["x_from_support_m"], d["F_fe_N"], "--", color="C3", label="FEM (ours), 20 Hz low-pass")
        ax.plot(d["x_asm2_m"], d["F_asm2_paper_values_N"], ":", lw=1, color="0.5", label="ASM2 (paper's k, μ)")
        ax.axhline(d["F_mean_N"], color="k", lw=0.5)
        ax.set_xlim(0, SPAN_LENGTH)
        ax.set_xlabel(f"x from the support at {d['span_start_m']:g} m [m]")
        ax.set_ylabel("F [N]")
        ax.set_title(f"{v} km/h (corr. FE-ASM2 {d['correlation_fe_asm2']:.2f})")
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=8)
    fig.suptitle("Contact force over the last span of the window (paper Fig. 15)")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _fig16(path, f16):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.4), layout="constrained")
    d = f16["asm2_dense"]
    ax.plot(d["speed_kmh"], d["sigma_asm2_N"], "-", color="C0", label="ASM2 (our k, μ)")
    ax.plot(d["speed_kmh"], d["sigma_asm2_paper_values_N"], ":", color="0.4", label="ASM2 (paper's k, μ)")
    v = np.asarray(f16["speed_kmh"], dtype=float)
    s = np.array([np.nan if x is None else x for x in f16["sigma_fe_N"]], dtype=float)
    ax.plot(v, s, "x--", color="C3", label="FEM (ours, co-simulation): 100 % F_m")
    ax.set_xlabel("v [km/h]")
    ax.set_ylabel(r"$\sigma$ [N] (20 Hz low-pass)")
    ax.set_title("Standard deviation of the contact force vs speed (paper Fig. 16)\n"
                 "F_m = 0.00097 v² + 70 N (Eq. 41); FE over x = 455-1625 m")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _fig18(path, f18, L_dense):
    plt, fig, axs = _grid(len(f18))
    for ax, (v, d) in zip(axs, f18.items()):
        ax.plot(L_dense, d["sigma_asm2_dense_N"], "-", color="C0", lw=1, label="ASM2 (our k, μ)")
        ax.plot(L_dense, d["sigma_asm2_paper_values_dense_N"], ":", color="0.5", lw=0.8,
                label="ASM2 (paper's k, μ)")
        s = np.array([np.nan if x is None else x for x in d["sigma_fe_trailing_N"]], dtype=float)
        ax.plot(d["separation_m"], s, "x--", color="C3", label="FEM (ours, monolithic)")
        ax.axhline(d["sigma_asm2_single_N"], color="C0", lw=0.5, ls="-.", label="ASM2 single pantograph")
        r = d["correlation_fe_asm2"]
        ax.set_title(f"{v} km/h" + ("" if r is None else f" (corr. FE-ASM2 at the FE points {r:.2f})"))
        ax.set_xlabel("L [m]")
        ax.set_ylabel(r"$\sigma_2$ [N]")
        ax.set_xlim(0, L_dense[-1])
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    axs[0].legend(fontsize=7)
    fig.suptitle("Trailing pantograph: σ of the contact force vs separation (paper Fig. 18)")
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ---- the part

def paper_dynamic(out_dir, mesh_size: float = DEFAULT_MESH_SIZE, progress: bool = True, model=None,
                  jobs: int = 2, quick: bool = False, results: dict | None = None, **kw) -> dict:
    """The paper's dynamic figures: sigma of the contact force vs speed (Fig. 16) with the
    harmonics and histories of Figs. 14-15 at 200, 250, 300 and 350 km/h from the same FE
    co-simulations, and the trailing pantograph's sigma vs separation (Fig. 18) from the
    monolithic FE solver, all beside ASM2's closed form (Eqs. 24-30, 45) with the k and mu
    fitted to our FE model (the static part's, taken from ``results["static"]`` when that was
    computed with the same mesh, else recomputed) and with the paper's own values.

    Writes fig14_harmonics.png, fig15_time_history.png, fig16_sigma_vs_speed.png and
    fig18_sigma_vs_separation.png into ``out_dir``. The FE runs go to ``jobs`` worker
    processes. ``quick``: 3 speeds (200, 300, 350 km/h) and 2 separations (20, 60 m) at
    300 and 350 km/h, for the tests. Returns the numbers (JSON-ready).
    """
    import os

    from catenary_model.design import load_design
    from catenary_model.fe_model import assemble
    from pantograph_model import LumpedPantograph, PantographParameters

    from .build import build_fmus

    mesh_size = _check_mesh_size(mesh_size)
    jobs = _check_jobs(jobs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    D = DYNAMIC
    timings: dict = {"load_average_at_start": list(os.getloadavg())}
    if model is None:
        model = assemble(load_design("seed"), mesh_size)
    timings["assemble_s"] = time.perf_counter() - t0

    # ASM2: our k and mu (the static part's, or the same computation), and the paper's values
    t = time.perf_counter()
    st = (results or {}).get("static") or {}
    if st.get("settings", {}).get("mesh_size_m") == mesh_size and "fig7" in st and "table1" in st:
        fit = {"kz_mean_N_per_m": st["fig7"]["kz_mean_N_per_m"], "k_N_per_m2": st["fig7"]["k_N_per_m2"],
               "mu_kg_per_m": st["table1"]["10-40"]["mu_kg_per_m"], "source": "the static part of this run"}
    else:
        fit = {**asm2_fit(model, progress), "source": "recomputed as in the static part (Fig. 7, Table 1)"}
    timings["asm2_fit_s"] = time.perf_counter() - t
    p_ours = replace(cm.SEED_ASM2, k=fit["k_N_per_m2"], mu=fit["mu_kg_per_m"])
    p_paper = cm.SEED_ASM2
    profile = model.config.z0_profile()
    Hp = LumpedPantograph(PantographParameters())

    speeds = tuple(D["quick_speeds_kmh"] if quick else D["speeds_kmh"])
    detail = tuple(v for v in speeds if v in D["detail_speeds_kmh"])
    seps = tuple(D["quick_separations_m"] if quick else D["separations_m"])
    sep_speeds = tuple(v for v in detail if not quick or v in D["quick_separation_speeds_kmh"])
    steady = {v: cm.steady_contact_forces(profile, v / 3.6, p_ours, Hp, mean_force=float(mean_force(v)))
              for v in detail}
    steady_paper = {v: cm.steady_contact_forces(profile, v / 3.6, p_paper, Hp, mean_force=float(mean_force(v)))
                    for v in detail}

    # the FE runs
    t = time.perf_counter()
    build_dir = build_fmus(log=None)["CatenaryFE"].parent
    timings["build_check_s"] = time.perf_counter() - t
    x0, x1 = D["x_start_m"], D["x_end_m"]
    cases = [{"kind": "cosim", "v_kmh": float(v), "mesh": mesh_size, "build_dir": str(build_dir),
              "harmonics": [int(k) for k in steady[v].n] if v in steady else None,
              "cost": 1.2 * (x1 - x0) / (v / 3.6)} for v in speeds]
    cases += [{"kind": "monolithic", "v_kmh": float(v), "L": float(L), "mesh": mesh_size,
               "cost": 1.05 * (x1 - x0 - L) / (v / 3.6)} for v in sep_speeds for L in seps]
    if progress:
        import sys
        print(f"paper, dynamic part: {len(speeds)} co-simulations and {len(cases) - len(speeds)} "
              f"monolithic runs on {jobs} process(es)", file=sys.stderr)
    t = time.perf_counter()
    runs = run_cases(cases, jobs=jobs, progress=progress)
    timings["runs_elapsed_s"] = time.perf_counter() - t
    cos = {c["v_kmh"]: r for c, r in zip(cases, runs) if c["kind"] == "cosim"}
    mono = {(c["v_kmh"], c["L"]): r for c, r in zip(cases, runs) if c["kind"] == "monolithic"}
    ok = lambda r: r.get("status") == "completed" and r.get("std", r.get("sigma_trailing_N")) is not None  # noqa: E731

    # Fig. 16
    v_arr = np.array(speeds, dtype=float)
    s_ours = cm.sigma_vs_speed(profile, v_arr / 3.6, p_ours, Hp)[0]
    s_paper = cm.sigma_vs_speed(profile, v_arr / 3.6, p_paper, Hp)[0]
    v_dense = np.arange(speeds[0], speeds[-1] + 1e-9, 1.0)
    s_fe = [cos[float(v)]["std"] if ok(cos[float(v)]) else None for v in speeds]
    fe_rows = []
    for v in speeds:
        r = dict(cos[float(v)])
        r.pop("harmonics", None)
        r.pop("record", None)
        fe_rows.append(r)
    res: dict = {}
    res["fig16"] = {
        "speed_kmh": list(speeds), "F_mean_N": mean_force(v_arr), "sigma_fe_N": s_fe,
        "sigma_asm2_N": s_ours, "sigma_asm2_paper_values_N": s_paper,
        "ratio_fe_to_asm2": [None if s is None else s / a for s, a in zip(s_fe, s_ours)],
        "ratio_fe_to_asm2_paper_values": [None if s is None else s / a for s, a in zip(s_fe, s_paper)],
        "fe_runs": fe_rows,
        "asm2_dense": {"speed_kmh": v_dense,
                       "sigma_asm2_N": cm.sigma_vs_speed(profile, v_dense / 3.6, p_ours, Hp)[0],
                       "sigma_asm2_paper_values_N": cm.sigma_vs_speed(profile, v_dense / 3.6, p_paper, Hp)[0]},
    }

    # Figs. 14-15 from the same runs
    f14, f15 = {}, {}
    a_win, b_win = D["window_m"]
    span0 = math.floor(b_win / SPAN_LENGTH + 1e-9) * SPAN_LENGTH - SPAN_LENGTH  # last whole span
    for v in detail:
        r, sr, sp = cos[float(v)], steady[v], steady_paper[v]
        Fm = float(mean_force(v))
        if "harmonics" not in r:
            continue
        Fn = np.asarray(r["harmonics"]["F_n"])
        f14[v] = {"F_mean_N": Fm, "n": sr.n, "frequency_hz": sr.omega / (2 * np.pi),
                  "amplitude_fe_N": np.abs(Fn), "amplitude_asm2_N": np.abs(sr.F[0]),
                  "amplitude_asm2_paper_values_N": np.abs(sp.F[0]),
                  "phase_fe_rad": np.angle(Fn), "phase_asm2_rad": np.angle(sr.F[0]),
                  "sigma_fe_from_harmonics_N": float(np.sqrt(0.5 * np.sum(np.abs(Fn) ** 2))),
                  "sigma_fe_time_domain_N": r["std"], "sigma_asm2_N": float(sr.sigma[0]),
                  "sigma_asm2_paper_values_N": float(sp.sigma[0]),
                  "mean_fe_from_fit_N": r["harmonics"]["mean_N"],
                  "window_m": [a_win, b_win]}
        x, Flp = np.asarray(r["record"]["x"]), np.asarray(r["record"]["F_lp"])
        sel = (x >= span0 - 1e-9) & (x < span0 + SPAN_LENGTH - 1e-9)
        xs, Fs = x[sel] - span0, Flp[sel]
        # the closed form's phases refer to x = v t measured from a support (x mod 65 m)
        Fa = sr.time_history(xs / sr.speed)[0]
        x_fine = np.linspace(0.0, SPAN_LENGTH, 651)
        # how far the FE history is shifted against ASM2's: the shift s [m] of the best
        # correlation of F_fe(x) with F_asm2(x - s) (the closed form is span-periodic)
        shifts = np.arange(-SPAN_LENGTH / 2, SPAN_LENGTH / 2, 0.25)
        corr = [_pearson(Fs, sr.time_history(((xs - s) % SPAN_LENGTH) / sr.speed)[0]) for s in shifts]
        best = int(np.nanargmax(np.array([np.nan if c is None else c for c in corr], dtype=float)))
        f15[v] = {"F_mean_N": Fm, "span_start_m": span0, "x_from_support_m": xs, "F_fe_N": Fs,
                  "x_asm2_m": x_fine, "F_asm2_N": sr.time_history(x_fine / sr.speed)[0],
                  "F_asm2_paper_values_N": sp.time_history(x_fine / sp.speed)[0],
                  "mean_fe_N": float(Fs.mean()), "mean_fe_rel_to_F_mean": float(Fs.mean() / Fm - 1.0),
                  "std_fe_over_span_N": float(Fs.std()), "std_asm2_over_span_N": float(Fa.std()),
                  "max_fe_N": float(Fs.max()), "min_fe_N": float(Fs.min()),
                  "max_asm2_N": float(Fa.max()), "min_asm2_N": float(Fa.min()),
                  "correlation_fe_asm2": _pearson(Fs, Fa),
                  "best_shift_m": float(shifts[best]), "correlation_at_best_shift": corr[best],
                  "rms_difference_N": float(np.sqrt(np.mean((Fs - Fa) ** 2))),
                  "decimation": r["record"]["decimation"]}
    res["fig14"] = {str(v): d for v, d in f14.items()}
    res["fig15"] = {str(v): d for v, d in f15.items()}

    # Fig. 18
    L0, L1, dL = D["asm2_separations_m"]
    L_dense = np.arange(L0, L1 + dL / 2, dL)

    def sigma2(L_values, v, params, row=1):  # row 1: trailing, 0: leading
        return np.array([cm.sigma_vs_speed(profile, [v / 3.6], params, Hp, separation=float(L))[row, 0]
                         for L in L_values])

    f18 = {}
    for v in sep_speeds:
        rows = [mono[(float(v), float(L))] for L in seps]
        s2 = [r["sigma_trailing_N"] if ok(r) else None for r in rows]
        a2 = sigma2(seps, v, p_ours)
        good = [i for i, s in enumerate(s2) if s is not None]
        fe_g, a_g = np.array([s2[i] for i in good]), a2[good]
        f18[v] = {"F_mean_N": float(mean_force(v)), "separation_m": list(seps), "sigma_fe_trailing_N": s2,
                  "sigma_fe_leading_N": [r.get("sigma_leading_N") for r in rows],
                  "sigma_asm2_leading_N": sigma2(seps, v, p_ours, row=0),
                  "sigma_asm2_N": a2, "sigma_asm2_paper_values_N": sigma2(seps, v, p_paper),
                  "ratio_fe_to_asm2": [None if s is None else s / a for s, a in zip(s2, a2)],
                  "mean_ratio_fe_to_asm2": float(fe_g.mean() / a_g.mean()) if good else None,
                  "correlation_fe_asm2": _pearson(fe_g, a_g),
                  "sigma_asm2_single_N": float(cm.sigma_vs_speed(profile, [v / 3.6], p_ours, Hp)[0, 0]),
                  "sigma_asm2_dense_N": sigma2(L_dense, v, p_ours),
                  "sigma_asm2_paper_values_dense_N": sigma2(L_dense, v, p_paper),
                  "runs": [{k: r.get(k) for k in ("L_m", "status", "message", "steps", "simulated_s",
                                                  "window_trailing_m", "mean_trailing_N",
                                                  "contact_loss_trailing_pct", "contact_loss_leading_pct",
                                                  "wall_s", "ms_per_step") if k in r} for r in rows]}
        d = f18[v]
        d["fe_L_of_min_sigma_m"] = float(seps[good[int(np.argmin(fe_g))]]) if good else None
        d["asm2_L_of_min_sigma_at_fe_points_m"] = float(seps[int(np.argmin(a2))])
        d["asm2_dense_L_of_min_sigma_m"] = float(L_dense[int(np.argmin(d["sigma_asm2_dense_N"]))])
    res["fig18"] = {str(v): d for v, d in f18.items()}
    res["fig18_asm2_separation_m"] = L_dense

    # the figures
    t = time.perf_counter()
    figures = []
    if f14:
        _fig14(out / "fig14_harmonics.png", f14)
        _fig15(out / "fig15_time_history.png", f15)
        figures += ["fig14_harmonics.png", "fig15_time_history.png"]
    _fig16(out / "fig16_sigma_vs_speed.png", res["fig16"])
    figures.append("fig16_sigma_vs_speed.png")
    if f18:
        _fig18(out / "fig18_sigma_vs_separation.png", f18, L_dense)
        figures.append("fig18_sigma_vs_separation.png")
    timings["figures_s"] = time.perf_counter() - t

    # checks: targets where there are some; the paper's qualitative claims as measured numbers
    checks = []
    n_cos = sum(ok(r) for r in cos.values())
    n_mono = sum(ok(r) for r in mono.values())
    checks.append(check_row("FE co-simulations completed", n_cos, len(cos), f"all {len(cos)}",
                            n_cos == len(cos)))
    checks.append(check_row("Fig 18 monolithic runs completed", n_mono, len(mono), f"all {len(mono)}",
                            n_mono == len(mono)))
    wc = [r.get("window_check") for r in cos.values() if ok(r)]
    worst = max((abs(val) for w in wc if w for key, val in w.items()
                 if key.endswith("_pct") and key.startswith("one_more")), default=None)
    checks.append(check_row("Fig 16 window: sigma per span", worst, None, "< 1 % (EN 50317 window)",
                            None if worst is None else worst < 1.0, "%"))
    if f15:
        dev = max(abs(d["mean_fe_rel_to_F_mean"]) for d in f15.values())
        checks.append(check_row("Fig 15 FE span mean vs F_m", 100 * dev, None, "< 2 %", dev < 0.02, "%"))
    ratios = res["fig16"]["ratio_fe_to_asm2"]
    for v, rt in zip(speeds, ratios):
        if v in D["detail_speeds_kmh"]:
            checks.append(check_row(f"Fig 16 sigma FE/ASM2 {v} km/h", rt, None,
                                    "none (paper: similar)", None))
    good_r = [(rt, v) for v, rt in zip(speeds, ratios) if rt is not None]
    if good_r:
        checks.append(check_row("Fig 16 speed of max FE/ASM2", max(good_r)[1], 350,
                                "none (paper: FEM higher at 350)", None, "km/h"))
    for v, d in f18.items():
        checks.append(check_row(f"Fig 18 mean FE/ASM2 {v} km/h", d["mean_ratio_fe_to_asm2"], None,
                                "none (paper: similar)", None))
        checks.append(check_row(f"Fig 18 corr(FE, ASM2) {v} km/h", d["correlation_fe_asm2"], None,
                                "none (paper: similar shape)", None))

    # settings and timings
    sc_run = cos[float(speeds[0])]
    res["settings"] = {
        "design": "seed", "mesh_size_m": mesh_size, "dt_s": D["dt_s"], "lowpass_hz": D["lowpass_hz"],
        "quick": bool(quick), "jobs": jobs, "speeds_kmh": list(speeds), "detail_speeds_kmh": list(detail),
        "separations_m": list(seps), "separation_speeds_kmh": list(sep_speeds), "x_start_m": x0, "x_end_m": x1, "window_m": [a_win, b_win],
        "window_s_per_speed": {str(v): cos[float(v)].get("window_s") for v in speeds},
        "fig15_span_m": [span0, span0 + SPAN_LENGTH],
        "mean_force": "F_m = 0.00097 v^2 + 70 N (v in km/h, Eq. 41) on catenary.F_mean and pantograph.F_static",
        "asm2_ours": {"T_N": p_ours.T, "k_N_per_m2": p_ours.k, "mu_kg_per_m": p_ours.mu,
                      "alpha_per_s": p_ours.alpha, "beta_s": p_ours.beta, **fit},
        "asm2_paper": {"T_N": p_paper.T, "k_N_per_m2": p_paper.k, "mu_kg_per_m": p_paper.mu,
                       "alpha_per_s": p_paper.alpha, "beta_s": p_paper.beta},
        "asm2_profile": "z0 of our FE line under gravity over its middle span (model.config.z0_profile())",
        "pantograph": "seed 3-mass (PantographParameters()), receptance Eq. 18 for ASM2",
        "solver": {
            "fig14_15_16": f"co-simulation of {SCENARIO} (CatenaryFE + Pantograph3Mass FMUs), "
                           f"{sc_run.get('algorithm')} coupling, tolerance {sc_run.get('tolerance')}, "
                           f"communication step {D['dt_s']:g} s",
            "fig14": "FE: Hann-weighted least squares of the raw force on the span harmonics over "
                     "the window (positions); ASM2: Eqs. 42-43",
            "fig15": "FE: 20 Hz low-passed force; ASM2: Eq. 28 with x = v t from the support",
            "fig18": "FE: in-process monolithic solver catenary_model.fe_monolithic.FEMonolithic "
                     "(HHT, 1 ms), trailing at x0 + v t, leading L ahead; ASM2: Eqs. 24-30",
        },
    }
    walls_c = [r.get("wall_s", 0.0) for r in cos.values()]
    walls_m = [r.get("wall_s", 0.0) for r in mono.values()]
    timings.update({
        "cosim_wall_s": {str(int(v)): cos[float(v)].get("wall_s") for v in speeds},
        "cosim_wall_sum_s": float(sum(walls_c)),
        "cosim_real_time_factor_mean": float(np.mean([r["simulated_s"] / r["wall_s"] for r in cos.values()
                                                      if r.get("wall_s")])) if cos else None,
        "monolithic_wall_sum_s": float(sum(walls_m)),
        "monolithic_ms_per_step_mean": float(np.mean([r["ms_per_step"] for r in mono.values()
                                                      if "ms_per_step" in r])) if mono else None,
        "parallel_efficiency": float((sum(walls_c) + sum(walls_m)) / (jobs * timings["runs_elapsed_s"])),
        "load_average_at_end": list(os.getloadavg()),
        "total_s": time.perf_counter() - t0,
    })
    res["timings"] = timings
    res["checks"] = checks
    res["figures"] = figures
    res["files"] = []
    res["pass"] = all(c["pass"] for c in checks if c["pass"] is not None)
    return _jsonable(res)


#: The parts of the paper: name -> function(out_dir, mesh_size=..., progress=..., model=None,
#: jobs=..., quick=..., results=...) -> dict (``results``: the parts already computed in the
#: same :func:`write_paper` call). They run in this order.
PARTS: dict[str, Callable[..., dict]] = {"static": paper_static, "dynamic": paper_dynamic}


def write_paper(out_dir, parts=("static", "dynamic"), mesh_size: float = DEFAULT_MESH_SIZE,
                progress: bool = True, model=None, jobs: int = 2, quick: bool = False) -> dict:
    """Run the given parts (names in :data:`PARTS`, run in that order) into ``out_dir`` and
    write ``paper.json`` (indent 2): {part name: its dict}. Results of other parts already in
    an existing ``paper.json`` are kept, so parts can be run one at a time (the dynamic part
    reuses the static part's fitted ASM2 values only when both run in the same call, else it
    recomputes them). ``model``: an FE model of the seed line shared by the parts (else each
    builds its own with ``mesh_size`` [m]); ``jobs``: worker processes of the dynamic part's FE
    runs; ``quick``: the dynamic part's reduced set of runs (tests)."""
    parts = list(parts)
    unknown = [p for p in parts if p not in PARTS]
    if unknown or not parts:
        raise cm.ParameterError(f"paper parts must be among {sorted(PARTS)} (got {parts})")
    mesh_size = _check_mesh_size(mesh_size)
    jobs = _check_jobs(jobs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "paper.json"
    doc = {}
    if path.exists():
        try:
            doc = json.loads(path.read_text())
        except (OSError, ValueError):
            doc = {}
        if not isinstance(doc, dict):
            doc = {}
    fresh: dict = {}
    for name in [p for p in PARTS if p in parts]:
        fresh[name] = PARTS[name](out, mesh_size=mesh_size, progress=progress, model=model, jobs=jobs,
                                  quick=quick, results=fresh)
        doc[name] = fresh[name]
        path.write_text(json.dumps(doc, indent=2, allow_nan=False))  # after every part
    return doc
