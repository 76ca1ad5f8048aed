"""The static part of ``pcosim paper``: the static and harmonic (v = 0) results of the seed
paper's Sec. 4 and the initial height of Sec. 5, from our FE model of the seed line.

One function per figure: each takes the :class:`Span` it is about (and what earlier figures
found), computes its numbers and returns a :class:`Figure`: the numbers for ``paper.json``,
the rows of the comparison table and how to draw its PNG.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Callable

import numpy as np

import catenary_model as cm
from catenary_model.fe import (DEFAULT_MESH_SIZE, FEModel, assemble, check_mesh_size, contact_field,
                               dominant_wavelength, harmonic_response, load_design, span_stiffness,
                               windowed_dft)

from .static_figures import plot_fig7, plot_fig8, plot_fig10, plot_fig11, plot_fig12, plot_fig13
from .pieces import (fe_point_deflection, fit_ranges, height_spectrum, largest_harmonics, string_deflection,
                     wavelength_sweep)
from .reference import FIT_RANGES_HZ, PAPER, check_row, jsonable, rel_ok

__all__ = ["Span", "Figure", "fig7", "fig8", "fig10", "table1", "fig12_13", "paper_static"]


@dataclass(frozen=True)
class Span:
    """The span of the seed line the static figures are about (the middle one)."""

    model: FEModel
    start: float  # x of its first support [m]
    length: float  # [m]
    nodes: np.ndarray  # contact-wire nodes in it, both supports included [m]
    kz: np.ndarray  # k_z at the nodes [N/m]
    kz_mean: float  # [N/m]
    in_span: np.ndarray  # mask of the droppers inside it

    @classmethod
    def middle(cls, model: FEModel) -> "Span":
        a, xs, kz, kz_mean = span_stiffness(model)
        conf = model.config
        in_span = (conf.dropper_x > a) & (conf.dropper_x < a + conf.span_length)
        return cls(model, a, conf.span_length, xs, kz, kz_mean, in_span)

    @property
    def tension(self) -> float:
        return self.model.design.contact_wire.T

    @property
    def dropper_x(self) -> np.ndarray:
        return self.model.config.dropper_x[self.in_span]

    @property
    def mid_node(self) -> float:
        """The contact-wire node nearest mid-span [m]."""
        xc = self.model.x_contact
        return float(xc[np.argmin(np.abs(xc - (self.start + self.length / 2)))])


@dataclass
class Figure:
    """What one figure gives: numbers (JSON keys -> values), comparison rows, drawings
    (file name -> function of the path), and how long the computation took [s]."""

    numbers: dict
    checks: list = field(default_factory=list)
    drawings: dict[str, Callable[[Path], None]] = field(default_factory=dict)
    seconds: float = 0.0


def fig7(span: Span) -> Figure:
    """Fig. 7: k_z along the span, its mean (Eq. 31) and the ASM2 support stiffness k it
    implies (Eq. 32)."""
    kz, kz_mean, a, xs = span.kz, span.kz_mean, span.start, span.nodes
    k = cm.support_stiffness_from_vertical_stiffness(kz_mean, span.tension)
    lo, hi = PAPER["kz_band_N_per_m"]
    kz_ref = PAPER["kz_mean_N_per_m"]
    ok_mean = rel_ok(kz_mean, kz_ref, PAPER["kz_mean_rel_tol"])
    ok_band = bool(kz.min() >= lo and kz.max() <= hi)
    kz_seed = cm.vertical_stiffness(cm.SEED_ASM2)
    numbers = {
        "kz_mean_N_per_m": kz_mean, "kz_min_N_per_m": float(kz.min()), "kz_max_N_per_m": float(kz.max()),
        "kz_min_at_m": float(xs[np.argmin(kz)] - a), "kz_max_at_m": float(xs[np.argmax(kz)] - a),
        "k_N_per_m2": k, "asm2_kz_ours_N_per_m": cm.vertical_stiffness(replace(cm.SEED_ASM2, k=k)),
        "asm2_kz_paper_k_N_per_m": kz_seed, "paper_k_N_per_m2": cm.SEED_ASM2.k,
        "target_kz_mean_N_per_m": kz_ref, "target_kz_mean_rel_tol": PAPER["kz_mean_rel_tol"],
        "target_kz_band_N_per_m": [lo, hi], "pass_kz_mean": ok_mean, "pass_kz_band": ok_band,
    }
    checks = [
        check_row("Fig 7 mean k_z", kz_mean, kz_ref, f"within 2 % of {kz_ref:g}", ok_mean, "N/m"),
        check_row("Fig 7 k_z min", float(kz.min()), lo, f">= {lo:g}", kz.min() >= lo, "N/m"),
        check_row("Fig 7 k_z max", float(kz.max()), hi, f"<= {hi:g}", kz.max() <= hi, "N/m"),
        check_row("Eq 32 k = k_z^2/(4T)", k, cm.SEED_ASM2.k, "none (follows k_z)", None, "N/m^2"),
    ]
    draw = partial(plot_fig7, xs=xs, kz=kz, kz_mean=kz_mean, a=a, kz_asm2_seed=kz_seed,
                   drop_x=span.dropper_x, span=span.length)
    return Figure({"fig7": numbers}, checks, {"fig7_stiffness.png": draw})


def fig8(span: Span, k: float, force: float = 100.0) -> Figure:
    """Fig. 8: the static deflection under a point force at mid-span and at the steady arm,
    beside ASM2's with the support stiffness k [N/m^2]."""
    model, a, T = span.model, span.start, span.tension
    xc = model.x_contact
    x_loads = [span.mid_node, a]
    w_fe = fe_point_deflection(model, x_loads, force)
    numbers = {"force_N": force, "asm2_k_N_per_m2": k, "asm2_w0_m": force / (2 * math.sqrt(k * T))}
    for j, (x0, name) in enumerate(zip(x_loads, ("mid_span", "steady_arm"))):
        i0 = int(np.argmin(np.abs(xc - x0)))
        sel = np.abs(xc - x0) <= 2 * span.length
        w_a = string_deflection(xc[sel], x0, force, k, T)
        numbers[name] = {"x_load_m": x0, "w0_fe_m": float(w_fe[j, i0]),
                         "kz_fe_N_per_m": force / float(w_fe[j, i0]),
                         "rms_normalised_difference": float(np.sqrt(np.mean(
                             (w_fe[j, sel] / w_fe[j, i0] - w_a / w_a.max()) ** 2)))}
    draw = partial(plot_fig8, xc=xc, w_fe=w_fe, x_loads=x_loads, labels=("mid-span", "steady arm"),
                   F=force, k=k, T=T, window=2 * span.length)
    return Figure({"fig8": numbers}, [], {"fig8_static_deflection.png": draw})


def fig10(span: Span, p_fit: cm.ASM2Parameters) -> Figure:
    """Fig. 10: the response to a unit harmonic force at mid-span at 10 Hz, v = 0 (Eq. 37),
    and its dominant wavelength by the variable-window DFT (Eqs. 38-40), beside ASM2's with
    the fitted parameters ``p_fit``."""
    model = span.model
    omega10 = 2 * np.pi * 10.0
    x_mid = span.mid_node
    lam10, lam_grid, W_fe = dominant_wavelength(model, omega10)
    u = harmonic_response(model, x_mid, omega10)
    dx = 0.05
    x_rel = np.arange(-2 * span.length, 2 * span.length + dx / 2, dx)
    w10 = contact_field(model, u, x_mid + x_rel).real
    w10_asm2 = cm.displacement(x_rel, omega10, 0.0, p_fit).real
    behind = dx * np.arange(1, int(np.ceil(7 * lam_grid.max() / dx)) + 2)
    W_asm2 = windowed_dft(cm.displacement(behind, omega10, 0.0, p_fit).real, dx, lam_grid)
    lam10_asm2_dft = float(lam_grid[np.nanargmax(W_asm2)])
    lam_ref = PAPER["wavelength_10Hz_m"]
    ok_lam = rel_ok(lam10, lam_ref, PAPER["wavelength_rel_tol"])
    numbers = {
        "frequency_hz": 10.0, "x_load_m": x_mid, "wavelength_fe_m": lam10,
        "wavelength_asm2_eq36_m": float(cm.wavelength_v0(omega10, p_fit)),
        "wavelength_asm2_dft_m": lam10_asm2_dft,
        "wavelength_asm2_paper_values_m": float(cm.wavelength_v0(omega10, cm.SEED_ASM2)),
        "target_m": lam_ref, "target_rel_tol": PAPER["wavelength_rel_tol"], "pass": ok_lam,
    }
    checks = [check_row("Fig 10 lambda(10 Hz)", lam10, lam_ref, f"within 3 % of {lam_ref:g}", ok_lam, "m")]
    draw = partial(plot_fig10, x_rel=x_rel, w_fe=w10, w_asm2=w10_asm2, lam=lam_grid, W_fe=W_fe,
                   W_asm2=W_asm2, lam_fe=lam10, lam_asm2=lam10_asm2_dft, mu=p_fit.mu)
    return Figure({"fig10": numbers}, checks, {"fig10_wavelength_10Hz.png": draw})


def table1(span: Span, k: float, progress: bool = True) -> tuple[Figure, cm.ASM2Parameters]:
    """Fig. 11 and Table 1: the FE's dominant wavelength at 5-40 Hz, mu fitted over three
    frequency ranges (Eq. 36), and the ASM1 critical speed sqrt(T/mu) (Sec. 3.3). Returns the
    figure and ASM2 with our k and the 10-40 Hz mu."""
    t = time.perf_counter()
    f_hz = np.arange(5.0, 40.0 + 1e-9, 1.0)
    lam = wavelength_sweep(span.model, f_hz, progress)
    sweep_s = time.perf_counter() - t
    p_k = replace(cm.SEED_ASM2, k=k)
    fits = fit_ranges(f_hz, lam, p_k)
    p_fit = replace(p_k, mu=fits["10-40"]["mu_kg_per_m"])
    mu_ref = PAPER["mu_fit_kg_per_m"]
    tol = PAPER["mu_rel_tol"]
    t1 = {name: {**fit, "paper_kg_per_m": mu_ref[name], "rel_difference": fit["mu_kg_per_m"] / mu_ref[name] - 1.0,
                 "within_rel_tol": rel_ok(fit["mu_kg_per_m"], mu_ref[name], tol)}
          for name, fit in fits.items()}
    t1["target_range_hz"] = "10-40"  # the only range with a target
    t1["pass"] = t1["10-40"]["within_rel_tol"]
    t1["target_rel_tol"] = tol
    vc = cm.critical_speed(p_fit)
    vc_ref = PAPER["critical_speed_m_per_s"]
    ok_vc = rel_ok(vc, vc_ref, PAPER["critical_speed_rel_tol"])
    numbers = {
        "fig11": {"frequency_hz": f_hz.tolist(), "wavelength_fe_m": lam.tolist(),
                  "wavelength_asm2_fit_m": cm.wavelength_v0(2 * np.pi * f_hz, p_fit).tolist(),
                  "asm2_k_N_per_m2": k},
        "table1": t1,
        "critical_speed": {"asm1_vc_m_per_s": vc, "asm1_vc_km_per_h": 3.6 * vc, "mu_kg_per_m": p_fit.mu,
                           "T_N": span.tension, "paper_m_per_s": vc_ref,
                           "target_rel_tol": PAPER["critical_speed_rel_tol"], "pass": ok_vc},
    }
    checks = []
    for name in FIT_RANGES_HZ:  # the targets hold the 10-40 Hz fit only; the others are compared
        has_target = name == "10-40"
        checks.append(check_row(f"Table 1 mu ({name} Hz)", fits[name]["mu_kg_per_m"], mu_ref[name],
                                f"within 3 % of {mu_ref[name]:g}" if has_target else "none (paper only)",
                                t1["pass"] if has_target else None, "kg/m"))
    checks.append(check_row("Sec 3.3 v_c = sqrt(T/mu)", vc, vc_ref, f"within 3 % of {vc_ref:g}", ok_vc, "m/s"))
    draw = partial(plot_fig11, f_hz=f_hz, lam=lam, params_fit=p_fit, params_paper=cm.SEED_ASM2)
    fig = Figure(numbers, checks, {"fig11_wavelength_vs_frequency.png": draw}, sweep_s)
    return fig, p_fit


def fig12_13(span: Span, out: Path, mesh_size: float) -> Figure:
    """Figs. 12-13: the contact-wire height under gravity over the span, written to
    ``out/z0_profile.txt`` (read back as ASM2 reads it), and its span harmonics (Eq. 26)."""
    conf, a = span.model.config, span.start
    profile = conf.z0_profile()
    prof_path = cm.write_profile(out / "z0_profile.txt", profile,
                                 comment=f"seed line, FE contact-wire height under gravity over span "
                                         f"{conf.span_index} (from x = {a:g} m), mesh {mesh_size:g} m")
    back = cm.read_profile(prof_path)
    x_fine = np.linspace(0.0, span.length, 6501)
    z_fine = conf.contact_height(a + x_fine)
    z_back = back.evaluate(x_fine, n_max=20)
    n, amp = height_spectrum(profile, 20)
    top = largest_harmonics(n, amp, 2)
    zlo, zhi = PAPER["z0_band_m"]
    ok_z = bool(z_fine.min() >= zlo and z_fine.max() <= zhi)
    ok_top = sorted(top) == sorted(PAPER["largest_harmonics"])
    drop_x = span.dropper_x
    d_len = conf.dropper_length[span.in_span]
    d_T = conf.dropper_tension[span.in_span]
    f12 = {"z0_min_m": float(z_fine.min()), "z0_max_m": float(z_fine.max()),
           "z0_mean_m": profile.mean, "target_band_m": [zlo, zhi], "pass": ok_z,
           "profile_file": prof_path.name, "profile_samples": int(profile.z.size),
           "dropper_x_from_support_m": (drop_x - a).tolist(),
           "dropper_length_m": d_len.tolist(), "dropper_tension_N": d_T.tolist(),
           "min_dropper_tension_N": float(d_T.min()),
           "min_dropper_tension_line_N": float(conf.dropper_tension.min()),
           "pass_droppers_in_tension": bool(d_T.min() > 0 and conf.dropper_tension.min() > 0)}
    f13 = {"harmonic": n.tolist(), "amplitude_m": amp.tolist(), "largest": top,
           "paper_largest": list(PAPER["largest_harmonics"]), "pass": ok_top}
    checks = [
        check_row("Fig 12 z0 min", float(z_fine.min()), zlo, f">= {zlo:g}", z_fine.min() >= zlo, "m"),
        check_row("Fig 12 z0 max", float(z_fine.max()), zhi, f"<= {zhi:g}", z_fine.max() <= zhi, "m"),
        check_row("Fig 12 min dropper tension", float(conf.dropper_tension.min()), None, "> 0",
                  f12["pass_droppers_in_tension"], "N"),
        check_row("Fig 13 largest harmonics", top, [7, 8], "7 and 8", ok_top),
    ]
    drawings = {"fig12_height.png": partial(plot_fig12, x=x_fine, z=z_fine, x_back=x_fine, z_back=z_back,
                                            drop_x=drop_x - a, drop_T=d_T),
                "fig13_height_spectrum.png": partial(plot_fig13, n=n, amp=amp, top=top, span=span.length)}
    return Figure({"fig12": f12, "fig13": f13, "_profile_file": prof_path.name}, checks, drawings)


def _timed(fn, *args, **kw) -> Figure:
    t = time.perf_counter()
    fig = fn(*args, **kw)
    fig.seconds = time.perf_counter() - t
    return fig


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
    mesh_size = check_mesh_size(mesh_size)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    if model is None:
        model = assemble(load_design("seed"), mesh_size)
    timings = {"assemble_s": time.perf_counter() - t0}
    t = time.perf_counter()
    span = Span.middle(model)  # k_z along the span: the bulk of Fig. 7's time
    f7 = fig7(span)
    f7.seconds = time.perf_counter() - t
    res: dict = {"settings": {"design": "seed", "mesh_size_m": mesh_size, "n_dof": int(model.n_dof),
                              "span_start_m": span.start, "span_length_m": span.length,
                              "tension_N": span.tension}}
    k = f7.numbers["fig7"]["k_N_per_m2"]
    f8 = _timed(fig8, span, k, force)
    t = time.perf_counter()
    t1, p_fit = table1(span, k, progress)
    f10 = fig10(span, p_fit)
    fig10_11_s = time.perf_counter() - t
    f12 = _timed(fig12_13, span, out, mesh_size)
    checks, drawn = [], []
    for f in (f7, f8, f10, t1, f12):  # the order of the comparison table and of the figures
        res.update({key: v for key, v in f.numbers.items() if not key.startswith("_")})
        checks += f.checks
        for name, draw in f.drawings.items():
            draw(out / name)
            drawn.append(name)
    timings.update({"fig7_s": f7.seconds, "fig8_s": f8.seconds, "wavelength_sweep_s": t1.seconds,
                    "wavelength_per_frequency_s": t1.seconds / len(res["fig11"]["frequency_hz"]),
                    "fig10_11_s": fig10_11_s, "fig12_13_s": f12.seconds,
                    "total_s": time.perf_counter() - t0})
    res["timings"] = timings
    res["checks"] = checks
    res["figures"] = drawn
    res["files"] = [f12.numbers["_profile_file"]]
    res["pass"] = all(c["pass"] for c in checks if c["pass"] is not None)
    return jsonable(res)
