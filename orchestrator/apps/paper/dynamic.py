"""The dynamic part of ``pcosim paper``: sigma of the contact force against speed (Fig. 16)
at 70, 80, 90 and 100 % of the mean force of Eq. 41 with the harmonics and the low-passed
history over a span (Figs. 14-15) at 200-350 km/h from FE co-simulations of
the shipped ``fe_single``, and the trailing pantograph's sigma against the separation
(Fig. 18) from the monolithic FE solver, beside ASM2's closed form with our fitted k and mu
(the static part's) and with the paper's values.

FE and ASM2 are compared on one definition of sigma, the ideal band limit below 20 Hz (the
closed form's, Eq. 45; the FE record's window band-limited by its discrete Fourier
transform), and shown on the other too: the zero-phase 4th-order Butterworth at 20 Hz of the
run summaries (EN 50317's practice; on ASM2, its harmonics weighted by the filter's gain).

One function per figure, each returning its numbers; :func:`paper_dynamic` runs the FE
cases once (on the study runner's workers: local processes or a Dask cluster), then the
figures, the checks and the drawings.
"""
from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import catenary_model as cm
from catenary_model.fe import DEFAULT_MESH_SIZE, assemble, check_mesh_size, load_design
from pantograph_model import LumpedPantograph, PantographParameters

from ...build import build_fmus
from ...stats import filter_gain, harmonic_std
from ...study import make_executor
from .dynamic_figures import plot_fig14, plot_fig15, plot_fig16, plot_fig18
from .pieces import asm2_fit
from .reference import DYNAMIC, SCENARIO, check_jobs, check_row, jsonable, pearson
from .runs import run_cosims, run_monolithic

__all__ = ["asm2_parameters", "asm2_butterworth", "asm2_sigma_butterworth", "cosim_cases", "fe_runs", "fig16",
           "fig14_15", "fig18", "dynamic_checks", "paper_dynamic"]

#: What the comparisons of FE and ASM2 take sigma as
COMMON_SIGMA = "ideal band limit below 20 Hz (the closed form's, Eq. 45)"

D = DYNAMIC


def _ok(r: dict) -> bool:
    """A run that completed and gave its sigma."""
    return r.get("status") == "completed" and r.get("std", r.get("sigma_trailing_N")) is not None


def asm2_parameters(model, mesh_size: float, results: dict | None, progress: bool):
    """ASM2 with our k and mu (the static part's of the same run at the same mesh, or the same
    computation) and with the paper's values: (fit summary, ours, paper's)."""
    st = (results or {}).get("static") or {}
    if st.get("settings", {}).get("mesh_size_m") == mesh_size and "fig7" in st and "table1" in st:
        fit = {"kz_mean_N_per_m": st["fig7"]["kz_mean_N_per_m"], "k_N_per_m2": st["fig7"]["k_N_per_m2"],
               "mu_kg_per_m": st["table1"]["10-40"]["mu_kg_per_m"], "source": "the static part of this run"}
    else:
        fit = {**asm2_fit(model, progress), "source": "recomputed as in the static part (Fig. 7, Table 1)"}
    p_ours = replace(cm.SEED_ASM2, k=fit["k_N_per_m2"], mu=fit["mu_kg_per_m"])
    p_paper = cm.SEED_ASM2
    return fit, p_ours, p_paper


def _asm2_wide(profile, v_kmh: float, params, Hp):
    """ASM2's steady single-pantograph response at ``v_kmh`` with F_m of Eq. 41 and its
    harmonics up to ``butterworth_harmonics_upto`` times the cut-off (what the Butterworth
    still passes)."""
    return cm.steady_contact_forces(profile, v_kmh / 3.6, params, Hp,
                                    mean_force=float(cm.max_mean_contact_force(v_kmh)),
                                    f_max_hz=D["butterworth_harmonics_upto"] * D["lowpass_hz"])


def asm2_butterworth(profile, v_kmh: float, params, Hp):
    """ASM2's steady single-pantograph response at ``v_kmh`` as the run summaries' zero-phase
    Butterworth passes it: :func:`_asm2_wide`'s harmonics each scaled by the filter's gain
    (:func:`~orchestrator.stats.filter_gain`; zero phase: no shift). A SteadyResult."""
    sr = _asm2_wide(profile, v_kmh, params, Hp)
    return replace(sr, F=sr.F * filter_gain(sr.omega / (2 * np.pi), D["lowpass_hz"], "butterworth", D["filter_order"]))


def asm2_sigma_butterworth(profile, speeds_kmh, params, Hp) -> np.ndarray:
    """ASM2's single-pantograph sigma [N] after the run summaries' zero-phase Butterworth at
    each speed [km/h]: sqrt(1/2 sum |F_n|^2 g(f_n)^2) (:func:`~orchestrator.stats.harmonic_std`)
    over :func:`_asm2_wide`'s harmonics."""
    out = []
    for v in np.atleast_1d(np.asarray(speeds_kmh, dtype=float)):
        sr = _asm2_wide(profile, float(v), params, Hp)
        out.append(float(harmonic_std(sr.F[0], sr.omega / (2 * np.pi), D["lowpass_hz"], "butterworth",
                                      D["filter_order"])))
    return np.array(out)


def cosim_cases(speeds, levels, level_speeds=None) -> list[tuple[float, float]]:
    """The co-simulations (speed [km/h], share of F_m): 100 % at every speed, the other
    ``levels`` at every speed or at ``level_speeds`` only; by speed, then share."""
    out = []
    for v in speeds:
        for share in sorted(set(levels) | {1.0}):
            if share == 1.0 or level_speeds is None or v in level_speeds:
                out.append((float(v), float(share)))
    return out


def fe_runs(cases, sep_speeds, seps, steady, span: float, mesh_size: float, executor, out_dir: Path,
            progress: bool, timings: dict):
    """The FE cases on ``executor``: a co-simulation per (speed, share of F_m) of ``cases`` (a
    study into ``out_dir/dynamic_cases``, with the span harmonics of the speeds in ``steady``
    at 100 %), then a monolithic run per speed in ``sep_speeds`` and separation. Returns
    ({(speed, share): run}, {(speed, L): run})."""
    t = time.perf_counter()
    build_fmus(log=None)
    timings["build_check_s"] = time.perf_counter() - t
    pairs = [(float(v), float(L)) for v in sep_speeds for L in seps]
    if progress:
        print(f"paper, dynamic part: {len(cases)} co-simulations and {len(pairs)} monolithic runs on "
              f"{executor.workers} {executor.name} worker(s)", file=sys.stderr)
    t = time.perf_counter()
    cos, _ = run_cosims(cases, mesh_size, {float(v): [int(k) for k in steady[v].n] for v in steady}, span,
                        out_dir / "dynamic_cases", executor, progress)
    timings["cosim_elapsed_s"] = time.perf_counter() - t
    mono = run_monolithic(pairs, mesh_size, executor, progress)
    timings["runs_elapsed_s"] = time.perf_counter() - t
    return cos, mono


def _ratios(fe, asm2) -> list:
    return [None if f is None else f / a for f, a in zip(fe, asm2)]


def fig16(speeds, levels, cos, profile, p_ours, p_paper, Hp) -> dict:
    """Fig. 16: sigma of the FE co-simulations at each share of F_m in ``levels`` (``cos``:
    {(speed, share): run}; a share not run at a speed gives None there) against ASM2's (one
    curve: in the linear closed form sigma does not depend on the mean force), at every
    speed and densely; both on the common definition (ideal band limit, ``sigma_*_N``,
    ``ratio_fe_to_asm2``) and after the summaries' Butterworth (``..._butterworth_...``)."""
    v_arr = np.array(speeds, dtype=float)
    s_ours = cm.sigma_vs_speed(profile, v_arr / 3.6, p_ours, Hp)[0]
    s_paper = cm.sigma_vs_speed(profile, v_arr / 3.6, p_paper, Hp)[0]
    s_ours_bw = asm2_sigma_butterworth(profile, v_arr, p_ours, Hp)
    v_dense = np.arange(speeds[0], speeds[-1] + 1e-9, 1.0)

    def fe(share, key):
        runs = [cos.get((float(v), float(share))) for v in speeds]
        return [r[key] if r is not None and _ok(r) else None for r in runs]

    per_level = {}
    for share in levels:
        s_i, s_b = fe(share, "std_ideal"), fe(share, "std_butterworth")
        per_level[f"{round(100 * share):d}"] = {
            "share_of_F_m": share, "F_mean_N": share * cm.max_mean_contact_force(v_arr),
            "run": [(float(v), float(share)) in cos for v in speeds],
            "sigma_fe_ideal_N": s_i, "sigma_fe_butterworth_N": s_b,
            "ratio_fe_to_asm2_ideal": _ratios(s_i, s_ours), "ratio_fe_to_asm2_butterworth": _ratios(s_b, s_ours_bw)}
    full = per_level["100"]
    fe_rows = []
    for v in speeds:
        r = dict(cos[(float(v), 1.0)])
        r.pop("harmonics", None)
        r.pop("record", None)
        fe_rows.append(r)
    return {
        "sigma_definition": COMMON_SIGMA, "force_levels": list(levels),
        "speed_kmh": list(speeds), "F_mean_N": cm.max_mean_contact_force(v_arr),
        "sigma_fe_N": full["sigma_fe_ideal_N"], "sigma_fe_butterworth_N": full["sigma_fe_butterworth_N"],
        "sigma_asm2_N": s_ours, "sigma_asm2_butterworth_N": s_ours_bw, "sigma_asm2_paper_values_N": s_paper,
        "ratio_fe_to_asm2": full["ratio_fe_to_asm2_ideal"],
        "ratio_fe_to_asm2_butterworth": full["ratio_fe_to_asm2_butterworth"],
        "ratio_fe_to_asm2_paper_values": _ratios(full["sigma_fe_ideal_N"], s_paper),
        "levels": per_level,
        "fe_runs": fe_rows,
        "asm2_dense": {"speed_kmh": v_dense,
                       "sigma_asm2_N": cm.sigma_vs_speed(profile, v_dense / 3.6, p_ours, Hp)[0],
                       "sigma_asm2_butterworth_N": asm2_sigma_butterworth(profile, v_dense, p_ours, Hp),
                       "sigma_asm2_paper_values_N": cm.sigma_vs_speed(profile, v_dense / 3.6, p_paper, Hp)[0]},
    }


def fig14_15(detail, cos, steady, steady_paper, steady_bw, span: float):
    """Figs. 14-15: at each detail speed, the FE force's span harmonics and its low-passed
    history over the last whole span of the window, against ASM2's; ``cos``: {speed: run at
    100 % F_m}, ``steady_bw``: {speed: ASM2 as the Butterworth passes it}. Both figures
    compare on the common definition (FE band-limited below 20 Hz against the closed form)
    and give the Butterworth's beside it. Returns (fig14, fig15, the start of that span [m])."""
    f14, f15 = {}, {}
    a_win, b_win = D["window_m"]
    span0 = math.floor(b_win / span + 1e-9) * span - span  # last whole span
    for v in detail:
        r, sr, sp, sb = cos[float(v)], steady[v], steady_paper[v], steady_bw[v]
        Fm = float(cm.max_mean_contact_force(v))
        if "harmonics" not in r:
            continue
        Fn = np.asarray(r["harmonics"]["F_n"])
        sigma_bw = float(sb.sigma[0])  # Eq. 45 on harmonics that carry the filter's gain
        f14[v] = {"F_mean_N": Fm, "n": sr.n, "frequency_hz": sr.omega / (2 * np.pi),
                  "amplitude_fe_N": np.abs(Fn), "amplitude_asm2_N": np.abs(sr.F[0]),
                  "amplitude_asm2_paper_values_N": np.abs(sp.F[0]),
                  "phase_fe_rad": np.angle(Fn), "phase_asm2_rad": np.angle(sr.F[0]),
                  "sigma_definition": COMMON_SIGMA,
                  "sigma_fe_from_harmonics_N": float(np.sqrt(0.5 * np.sum(np.abs(Fn) ** 2))),
                  "sigma_fe_ideal_N": r.get("std_ideal"), "sigma_fe_butterworth_N": r.get("std_butterworth"),
                  "sigma_fe_time_domain_N": r["std"], "sigma_asm2_N": float(sr.sigma[0]),
                  "sigma_asm2_butterworth_N": sigma_bw,
                  "sigma_asm2_paper_values_N": float(sp.sigma[0]),
                  "ratio_fe_to_asm2": r["std_ideal"] / float(sr.sigma[0]) if r.get("std_ideal") else None,
                  "ratio_fe_to_asm2_butterworth": r["std_butterworth"] / sigma_bw if r.get("std_butterworth") else None,
                  "mean_fe_from_fit_N": r["harmonics"]["mean_N"],
                  "window_m": [a_win, b_win]}
        x = np.asarray(r["record"]["x"])
        sel = (x >= span0 - 1e-9) & (x < span0 + span - 1e-9)
        xs = x[sel] - span0
        Fs, Fs_bw = np.asarray(r["record"]["F_ideal"])[sel], np.asarray(r["record"]["F_lp"])[sel]
        # the closed form's phases refer to x = v t measured from a support (x mod the span)
        Fa, Fa_bw = sr.time_history(xs / sr.speed)[0], sb.time_history(xs / sb.speed)[0]
        x_fine = np.linspace(0.0, span, 651)
        # how far the FE history is shifted against ASM2's: the shift s [m] of the best
        # correlation of F_fe(x) with F_asm2(x - s) (the closed form is span-periodic)
        shifts = np.arange(-span / 2, span / 2, 0.25)
        corr = [pearson(Fs, sr.time_history(((xs - s) % span) / sr.speed)[0]) for s in shifts]
        best = int(np.nanargmax(np.array([np.nan if c is None else c for c in corr], dtype=float)))
        f15[v] = {"F_mean_N": Fm, "span_start_m": span0, "sigma_definition": COMMON_SIGMA,
                  "x_from_support_m": xs, "F_fe_N": Fs, "F_fe_butterworth_N": Fs_bw,
                  "x_asm2_m": x_fine, "F_asm2_N": sr.time_history(x_fine / sr.speed)[0],
                  "F_asm2_butterworth_N": sb.time_history(x_fine / sb.speed)[0],
                  "F_asm2_paper_values_N": sp.time_history(x_fine / sp.speed)[0],
                  "mean_fe_N": float(Fs.mean()), "mean_fe_rel_to_F_mean": float(Fs.mean() / Fm - 1.0),
                  "std_fe_over_span_N": float(Fs.std()), "std_asm2_over_span_N": float(Fa.std()),
                  "std_fe_butterworth_over_span_N": float(Fs_bw.std()),
                  "std_asm2_butterworth_over_span_N": float(Fa_bw.std()),
                  "max_fe_N": float(Fs.max()), "min_fe_N": float(Fs.min()),
                  "max_asm2_N": float(Fa.max()), "min_asm2_N": float(Fa.min()),
                  "correlation_fe_asm2": pearson(Fs, Fa),
                  "correlation_fe_asm2_butterworth": pearson(Fs_bw, Fa_bw),
                  "best_shift_m": float(shifts[best]), "correlation_at_best_shift": corr[best],
                  "rms_difference_N": float(np.sqrt(np.mean((Fs - Fa) ** 2))),
                  "rms_difference_butterworth_N": float(np.sqrt(np.mean((Fs_bw - Fa_bw) ** 2))),
                  "decimation": r["record"]["decimation"]}
    return f14, f15, span0


def fig18(sep_speeds, seps, mono, profile, p_ours, p_paper, Hp):
    """Fig. 18: the trailing pantograph's sigma against the separation L, the monolithic FE
    runs against ASM2's (at the FE points and densely), on the common definition (the FE's
    Butterworth sigma beside it). Returns (fig18, the dense L [m])."""
    L0, L1, dL = D["asm2_separations_m"]
    L_dense = np.arange(L0, L1 + dL / 2, dL)

    def sigma2(L_values, v, params, row=1):  # row 1: trailing, 0: leading
        return np.array([cm.sigma_vs_speed(profile, [v / 3.6], params, Hp, separation=float(L))[row, 0]
                         for L in L_values])

    f18 = {}
    for v in sep_speeds:
        rows = [mono[(float(v), float(L))] for L in seps]
        s2 = [r.get("sigma_trailing_ideal_N") if _ok(r) else None for r in rows]
        a2 = sigma2(seps, v, p_ours)
        good = [i for i, s in enumerate(s2) if s is not None]
        fe_g, a_g = np.array([s2[i] for i in good]), a2[good]
        f18[v] = {"F_mean_N": float(cm.max_mean_contact_force(v)), "separation_m": list(seps),
                  "sigma_definition": COMMON_SIGMA, "sigma_fe_trailing_N": s2,
                  "sigma_fe_leading_N": [r.get("sigma_leading_ideal_N") for r in rows],
                  "sigma_fe_trailing_butterworth_N": [r.get("sigma_trailing_N") if _ok(r) else None for r in rows],
                  "sigma_fe_leading_butterworth_N": [r.get("sigma_leading_N") for r in rows],
                  "sigma_asm2_leading_N": sigma2(seps, v, p_ours, row=0),
                  "sigma_asm2_N": a2, "sigma_asm2_paper_values_N": sigma2(seps, v, p_paper),
                  "ratio_fe_to_asm2": [None if s is None else s / a for s, a in zip(s2, a2)],
                  "mean_ratio_fe_to_asm2": float(fe_g.mean() / a_g.mean()) if good else None,
                  "correlation_fe_asm2": pearson(fe_g, a_g),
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
    return f18, L_dense


def dynamic_checks(speeds, cos, mono, f15, f16, f18) -> list:
    """The comparison rows: targets where there are some; the paper's qualitative claims as
    measured numbers. FE against ASM2 on the common definition of sigma (ideal band limit
    below 20 Hz); ``cos``: {(speed, share of F_m): run}."""
    checks = []
    n_cos = sum(_ok(r) for r in cos.values())
    n_mono = sum(_ok(r) for r in mono.values())
    checks.append(check_row("FE co-simulations completed", n_cos, len(cos), f"all {len(cos)}",
                            n_cos == len(cos)))
    checks.append(check_row("Fig 18 monolithic runs completed", n_mono, len(mono), f"all {len(mono)}",
                            n_mono == len(mono)))
    wc = [r.get("window_check") for r in cos.values() if _ok(r)]
    worst = max((abs(val) for w in wc if w for key, val in w.items()
                 if key.endswith("_pct") and key.startswith("one_more")), default=None)
    checks.append(check_row("Fig 16 window: sigma per span", worst, None, "< 1 % (EN 50317 window)",
                            None if worst is None else worst < 1.0, "%"))
    if f15:
        dev = max(abs(d["mean_fe_rel_to_F_mean"]) for d in f15.values())
        checks.append(check_row("Fig 15 FE span mean vs F_m", 100 * dev, None, "< 2 %", dev < 0.02, "%"))
    ratios = f16["ratio_fe_to_asm2"]
    for v, rt in zip(speeds, ratios):
        if v in D["detail_speeds_kmh"]:
            checks.append(check_row(f"Fig 16 sigma FE/ASM2 {v} km/h (ideal < 20 Hz)", rt, None,
                                    "none (paper: similar)", None))
    good_r = [(rt, v) for v, rt in zip(speeds, ratios) if rt is not None]
    if good_r:
        checks.append(check_row("Fig 16 speed of max FE/ASM2 (ideal < 20 Hz)", max(good_r)[1], 350,
                                "none (paper: FEM higher at 350)", None, "km/h"))
    full = f16["levels"]["100"]["sigma_fe_ideal_N"]
    for name, d in f16["levels"].items():
        if name == "100":
            continue
        rt = [a / b for a, b in zip(d["sigma_fe_ideal_N"], full) if a is not None and b is not None]
        rf = [r for r in d["ratio_fe_to_asm2_ideal"] if r is not None]
        if rt:
            checks.append(check_row(f"Fig 16 FE sigma at {name} % / 100 % F_m, mean (ideal < 20 Hz)",
                                    float(np.mean(rt)), None, "none (linear model: 1)", None))
            checks.append(check_row(f"Fig 16 mean sigma FE/ASM2 at {name} % F_m (ideal < 20 Hz)",
                                    float(np.mean(rf)), None, "none (paper: similar)", None))
    for v, d in f18.items():
        checks.append(check_row(f"Fig 18 mean FE/ASM2 {v} km/h (ideal < 20 Hz)", d["mean_ratio_fe_to_asm2"], None,
                                "none (paper: similar)", None))
        checks.append(check_row(f"Fig 18 corr(FE, ASM2) {v} km/h", d["correlation_fe_asm2"], None,
                                "none (paper: similar shape)", None))
    return checks


def _settings(mesh_size, quick, executor, speeds, detail, seps, sep_speeds, cos, cases, span0, span, fit, p_ours,
              p_paper) -> dict:
    x0, x1 = D["x_start_m"], D["x_end_m"]
    a_win, b_win = D["window_m"]
    sc_run = cos[float(speeds[0])]
    settings = {
        "design": "seed", "mesh_size_m": mesh_size, "dt_s": D["dt_s"], "lowpass_hz": D["lowpass_hz"],
        "sigma": {"common": COMMON_SIGMA,
                  "also": f"zero-phase Butterworth of order {D['filter_order']} at {D['lowpass_hz']:g} Hz (the run "
                          "summaries' std; on ASM2 its harmonics up to "
                          f"{D['butterworth_harmonics_upto']:g} x the cut-off weighted by the filter's gain)"},
        "force_levels": sorted({share for _, share in cases}),
        "cosim_cases": [[v, share] for v, share in cases],
        "quick": bool(quick), "jobs": executor.workers, "executor": executor.name,
        "fe_cases_folder": "dynamic_cases", "speeds_kmh": list(speeds), "detail_speeds_kmh": list(detail),
        "separations_m": list(seps), "separation_speeds_kmh": list(sep_speeds), "x_start_m": x0, "x_end_m": x1, "window_m": [a_win, b_win],
        "window_s_per_speed": {str(v): cos[float(v)].get("window_s") for v in speeds},
        "fig15_span_m": [span0, span0 + span],
        "mean_force": "F_m = 0.00097 v^2 + 70 N (v in km/h, Eq. 41) on catenary.F_mean and pantograph.F_static; "
                      "Fig. 16 also at 70, 80 and 90 % of it",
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
            "fig15": "FE: the window's force band-limited below 20 Hz (and the 20 Hz Butterworth's); "
                     "ASM2: Eq. 28 with x = v t from the support (and its harmonics weighted by the "
                     "Butterworth's gain)",
            "fig18": "FE: in-process monolithic solver catenary_model.fe.FEMonolithic "
                     "(HHT, 1 ms), trailing at x0 + v t, leading L ahead; ASM2: Eqs. 24-30",
        },
    }
    return settings


def _run_timings(timings: dict, cos, mono, workers: int, t0: float) -> None:
    walls_c = [r.get("wall_s") or 0.0 for r in cos.values()]
    walls_m = [r.get("wall_s", 0.0) for r in mono.values()]
    timings.update({
        "cosim_wall_s": {f"{v:g} km/h, {100 * share:g} %": r.get("wall_s") for (v, share), r in cos.items()},
        "cosim_wall_sum_s": float(sum(walls_c)),
        "cosim_real_time_factor_mean": float(np.mean([r["simulated_s"] / r["wall_s"] for r in cos.values()
                                                      if r.get("wall_s")])) if cos else None,
        "monolithic_wall_sum_s": float(sum(walls_m)),
        "monolithic_ms_per_step_mean": float(np.mean([r["ms_per_step"] for r in mono.values()
                                                      if "ms_per_step" in r])) if mono else None,
        "parallel_efficiency": float((sum(walls_c) + sum(walls_m)) / (workers * timings["runs_elapsed_s"])),
        "load_average_at_end": list(os.getloadavg()),
        "total_s": time.perf_counter() - t0,
    })


def paper_dynamic(out_dir, mesh_size: float = DEFAULT_MESH_SIZE, progress: bool = True, model=None,
                  jobs: int = 2, quick: bool = False, results: dict | None = None, scheduler: str | None = None,
                  dask_local: int | None = None, **kw) -> dict:
    """The paper's dynamic figures: sigma of the contact force vs speed (Fig. 16, the FE at 70,
    80, 90 and 100 % of F_m of Eq. 41) with the harmonics and histories of Figs. 14-15 at 200,
    250, 300 and 350 km/h from the same FE co-simulations (those at 100 %), and the trailing
    pantograph's sigma vs separation (Fig. 18) from the monolithic FE solver, all beside ASM2's closed form (Eqs. 24-30, 45) with the k and mu
    fitted to our FE model (the static part's, taken from ``results["static"]`` when that was
    computed with the same mesh, else recomputed) and with the paper's own values.

    Writes fig14_harmonics.png, fig15_time_history.png, fig16_sigma_vs_speed.png and
    fig18_sigma_vs_separation.png into ``out_dir``, the co-simulations' cases into
    ``out_dir/dynamic_cases`` (a study folder: a second run skips the cases done). The FE runs
    go to ``jobs`` local worker processes, or to a Dask cluster (``scheduler``'s address, or
    ``dask_local`` workers started here). ``quick``: 3 speeds (200, 300, 350 km/h) at 100 % F_m
    and 350 km/h at 70 % too, and 2 separations (20, 60 m) at 300 and 350 km/h, for the tests.
    Returns the numbers (JSON-ready).
    """
    mesh_size = check_mesh_size(mesh_size)
    jobs = check_jobs(jobs)
    with make_executor(jobs, scheduler, dask_local) as executor:  # the workers start while ASM2 is fitted
        return _paper_dynamic(Path(out_dir), mesh_size, progress, model, quick, results, executor)


def _paper_dynamic(out: Path, mesh_size: float, progress: bool, model, quick: bool, results, executor) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    timings: dict = {"load_average_at_start": list(os.getloadavg())}
    if model is None:
        model = assemble(load_design("seed"), mesh_size)
    timings["assemble_s"] = time.perf_counter() - t0
    span = model.config.span_length

    t = time.perf_counter()
    fit, p_ours, p_paper = asm2_parameters(model, mesh_size, results, progress)
    timings["asm2_fit_s"] = time.perf_counter() - t
    profile = model.config.z0_profile()
    Hp = LumpedPantograph(PantographParameters())

    speeds = tuple(D["quick_speeds_kmh"] if quick else D["speeds_kmh"])
    detail = tuple(v for v in speeds if v in D["detail_speeds_kmh"])
    seps = tuple(D["quick_separations_m"] if quick else D["separations_m"])
    sep_speeds = tuple(v for v in detail if not quick or v in D["quick_separation_speeds_kmh"])
    steady = {v: cm.steady_contact_forces(profile, v / 3.6, p_ours, Hp,
                                          mean_force=float(cm.max_mean_contact_force(v))) for v in detail}
    steady_paper = {v: cm.steady_contact_forces(profile, v / 3.6, p_paper, Hp,
                                                mean_force=float(cm.max_mean_contact_force(v))) for v in detail}
    steady_bw = {v: asm2_butterworth(profile, v, p_ours, Hp) for v in detail}
    levels = tuple(D["quick_force_levels"] if quick else D["force_levels"])
    cases = cosim_cases(speeds, levels, D["quick_force_level_speeds_kmh"] if quick else None)

    cos_all, mono = fe_runs(cases, sep_speeds, seps, steady, span, mesh_size, executor, out, progress, timings)
    cos = {v: cos_all[(float(v), 1.0)] for v in map(float, speeds)}  # at 100 % F_m
    res: dict = {"fig16": fig16(speeds, levels, cos_all, profile, p_ours, p_paper, Hp)}
    f14, f15, span0 = fig14_15(detail, cos, steady, steady_paper, steady_bw, span)
    res["fig14"] = {str(v): d for v, d in f14.items()}
    res["fig15"] = {str(v): d for v, d in f15.items()}
    f18, L_dense = fig18(sep_speeds, seps, mono, profile, p_ours, p_paper, Hp)
    res["fig18"] = {str(v): d for v, d in f18.items()}
    res["fig18_asm2_separation_m"] = L_dense

    t = time.perf_counter()
    figures = []
    if f14:
        plot_fig14(out / "fig14_harmonics.png", f14)
        plot_fig15(out / "fig15_time_history.png", f15, span)
        figures += ["fig14_harmonics.png", "fig15_time_history.png"]
    plot_fig16(out / "fig16_sigma_vs_speed.png", res["fig16"])
    figures.append("fig16_sigma_vs_speed.png")
    if f18:
        plot_fig18(out / "fig18_sigma_vs_separation.png", f18, L_dense)
        figures.append("fig18_sigma_vs_separation.png")
    timings["figures_s"] = time.perf_counter() - t

    checks = dynamic_checks(speeds, cos_all, mono, f15, res["fig16"], f18)
    res["settings"] = _settings(mesh_size, quick, executor, speeds, detail, seps, sep_speeds, cos, cases, span0, span,
                                fit, p_ours, p_paper)
    _run_timings(timings, cos_all, mono, executor.workers, t0)
    res["timings"] = timings
    res["checks"] = checks
    res["figures"] = figures
    res["files"] = []
    res["pass"] = all(c["pass"] for c in checks if c["pass"] is not None)
    return jsonable(res)
