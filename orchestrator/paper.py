"""The seed paper's FE figures from our FE catenary, beside ASM2: ``pcosim paper --out DIR``.

The paper is made of *parts*; each writes its PNG figures into the output folder and
returns a JSON-ready dict of numbers, and :func:`write_paper` gathers them in
``paper.json``. The parts are registered in :data:`PARTS` (name -> function):

- ``static``: the static and harmonic (v = 0) results of Sec. 4 and the initial height of
  Sec. 5 -- Fig. 7 (vertical stiffness k_z along a span, Eqs. 31-32), Fig. 8 (static
  deflection under a point force), Figs. 10-11 and Table 1 (dominant wavelength of the
  harmonic response and the fitted linear density, Eqs. 33-40), the ASM1 critical speed
  (Sec. 3.3) and Figs. 12-13 (contact-wire height under gravity and its spectrum).
- ``dynamic`` (not written yet): sigma of the contact force vs speed and separation
  (Figs. 14-16, 18). To add it, write ``paper_dynamic(out_dir, mesh_size=..., progress=...,
  model=None) -> dict`` following the contract of :func:`paper_static` and add it to
  :data:`PARTS`; :func:`write_paper` and the command line pick it up.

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

__all__ = ["PAPER", "PARTS", "paper_static", "write_paper", "middle_span_nodes",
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
                 force: float = 100.0) -> dict:
    """The paper's static and v = 0 harmonic figures from our FE model of the seed line.

    Writes fig7_stiffness.png, fig8_static_deflection.png, fig10_wavelength_10Hz.png,
    fig11_wavelength_vs_frequency.png, fig12_height.png, fig13_height_spectrum.png and
    z0_profile.txt (the format of :func:`catenary_model.write_profile`, readable by the closed
    form and the CatenaryASM2 FMU as ``z0_file``) into ``out_dir``. ``model``: an assembled
    FE model of the seed design to reuse (else built with ``mesh_size`` [m]); ``force``: the
    static point force of Fig. 8 [N]. Returns the numbers (JSON-ready).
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


#: The parts of the paper: name -> function(out_dir, mesh_size=..., progress=..., model=None) -> dict.
#: A "dynamic" part (sigma vs speed, Figs. 14-16, 18) is to be added here.
PARTS: dict[str, Callable[..., dict]] = {"static": paper_static}


def write_paper(out_dir, parts=("static",), mesh_size: float = DEFAULT_MESH_SIZE, progress: bool = True,
                model=None) -> dict:
    """Run the given parts (names in :data:`PARTS`) into ``out_dir`` and write ``paper.json``
    (indent 2): {part name: its dict}. Results of other parts already in an existing
    ``paper.json`` are kept, so parts can be run one at a time. ``model``: an FE model of the
    seed line shared by the parts (else each builds its own with ``mesh_size`` [m])."""
    unknown = [p for p in parts if p not in PARTS]
    if unknown or not parts:
        raise cm.ParameterError(f"paper parts must be among {sorted(PARTS)} (got {list(parts)})")
    mesh_size = _check_mesh_size(mesh_size)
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
    for name in parts:
        doc[name] = PARTS[name](out, mesh_size=mesh_size, progress=progress, model=model)
    path.write_text(json.dumps(doc, indent=2, allow_nan=False))
    return doc
