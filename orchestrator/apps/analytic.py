"""``pcosim analytic ...``: receptances, steady contact forces and the analytic demo."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import catenary_model as cm
import pantograph_model as pm
from pantograph_model.parameters import MAX_STATIC_UPLIFT

from ..plots import pyplot
from .common import cx, out_dir

__all__ = ["harmonic_argument", "cmd_receptance", "cmd_steady", "cmd_analytic_demo",
           "MAX_SPEED_KMH", "MAX_FREQ_HZ"]


#: Upper ends of the ranges the command line accepts (far beyond any catenary).
_STRING_LIMITS = {"tension": 1e8, "support_stiffness": 1e8, "density": 1e4, "alpha": 1e3, "beta": 1.0}


def _string_params(a) -> cm.ASM2Parameters:
    names = {"T": "--tension", "k": "--support-stiffness", "mu": "--density",
             "alpha": "--alpha", "beta": "--beta"}
    for attr, top in _STRING_LIMITS.items():
        val = getattr(a, attr)
        if np.isfinite(val) and val > top:
            flag = "--" + attr.replace("_", "-")
            raise cm.ParameterError(f"{flag} must be at most {top:g} (got {val:g})")
    try:
        return cm.ASM2Parameters(T=a.tension, k=a.support_stiffness, mu=a.density,
                                 alpha=a.alpha, beta=a.beta)
    except cm.ParameterError as exc:
        msg = str(exc)
        for key, flag in names.items():
            msg = msg.replace(f"parameter '{key}'", f"{flag} ({key})")
        raise cm.ParameterError(msg) from None


MAX_SPEED_KMH = 2000.0  # far beyond any train; keeps the polynomial coefficients finite
MAX_FREQ_HZ = 1.0e5


def _speed(a) -> float:
    v = a.speed_kmh
    if not np.isfinite(v) or v < 0 or v > MAX_SPEED_KMH:
        raise cm.ParameterError(f"--speed-kmh must be in [0, {MAX_SPEED_KMH:g}] km/h (got {v:g})")
    return v / 3.6


def cmd_receptance(a) -> int:
    params = _string_params(a)
    v = _speed(a)
    if not np.isfinite(a.freq_hz) or abs(a.freq_hz) > MAX_FREQ_HZ:
        raise cm.ParameterError(f"--freq-hz must be in [-{MAX_FREQ_HZ:g}, {MAX_FREQ_HZ:g}] Hz "
                                f"(got {a.freq_hz:g})")
    if not np.isfinite(a.separation_m) or a.separation_m < 0:
        raise cm.ParameterError(f"--separation-m must be >= 0 m (got {a.separation_m:g})")
    omega = 2 * np.pi * a.freq_hz
    p = cm.poles(omega, v, params)
    h11, h12, h21 = cm.receptances(omega, v, a.separation_m, params)
    kap = [k for k in p.kappa if np.isfinite(k)]
    if not all(np.isfinite(complex(h)) for h in (h11, h12, h21)):
        raise cm.ParameterError("the receptances are not finite: the inputs are out of the "
                                "model's numerical range")
    out = {
        "speed_kmh": a.speed_kmh, "freq_hz": a.freq_hz, "separation_m": a.separation_m,
        "parameters": params.to_dict(),
        "poles": [cx(k) for k in kap],
        "H11": cx(h11), "H12": cx(h12), "H21": cx(h21),
        "units": {"poles": "1/m", "H": "m/N"},
    }
    if a.json:
        print(json.dumps(out, allow_nan=False))
    else:
        print(f"ASM2 at {a.speed_kmh:g} km/h, {a.freq_hz:g} Hz, L = {a.separation_m:g} m")
        for k in kap:
            side = "ahead (Im<0)" if k.imag < 0 else "behind (Im>0)"
            print(f"  pole {k.real:+.6e} {k.imag:+.6e}j 1/m   {side}")
        for name in ("H11", "H12", "H21"):
            z = complex(*out[name])
            print(f"  {name} = {z.real:+.6e} {z.imag:+.6e}j m/N   |{name}| = {abs(z):.6e}")
    return 0


def harmonic_argument(text: str):
    """argparse type of ``--harmonic N:AMPLITUDE_MM[:PHASE_DEG]``: (n, Z_n [m])."""
    try:
        return cm.parse_harmonic(text)
    except cm.ProfileError as exc:
        raise argparse.ArgumentTypeError(f"--harmonic {exc}") from None


def _profile(a) -> cm.HeightProfile:
    if a.profile and a.harmonic:
        raise cm.ParameterError("give either --profile FILE or --harmonic, not both")
    if a.profile:
        return cm.read_profile(a.profile, span_length=a.span_m)
    if a.harmonic:
        span = cm.analytic.profile.DEFAULT_SPAN_LENGTH if a.span_m is None else a.span_m
        if not np.isfinite(span) or span <= 0:
            raise cm.ParameterError(f"--span-m must be > 0 m (got {span:g})")
        amps: dict[int, complex] = {}
        for n, z in a.harmonic:
            amps[n] = amps.get(n, 0) + z
        v = max(a.speed_kmh / 3.6, 1e-9)
        needed = 2 * a.fmax_hz * span / v + 8  # every harmonic below fmax resolved
        if needed > 2e6:
            raise cm.ParameterError(f"--speed-kmh {a.speed_kmh:g} is too low for harmonics of a "
                                    f"{span:g} m span up to {a.fmax_hz:g} Hz (valid: > "
                                    f"{2 * a.fmax_hz * span / 2e6 * 3.6:.3g} km/h)")
        return cm.harmonic_profile(span, amps, samples=int(max(cm.harmonic_samples(amps), needed)))
    raise cm.ParameterError("give the initial height: --profile FILE or --harmonic N:AMP_MM[:PHASE_DEG]")


def _pantograph(a) -> pm.LumpedPantograph:
    params = pm.PantographParameters.from_toml(a.pantograph) if a.pantograph else pm.SEED_PANTOGRAPH
    return pm.LumpedPantograph(params)


#: The most pantographs ``analytic steady`` takes (its work grows with N^2 receptances).
MAX_PANTOGRAPHS = 64


def _offsets(a) -> tuple[float, ...]:
    """The pantographs' offsets from --pantographs, --separation-m and --offsets."""
    n = a.pantographs
    if n is not None and not 1 <= n <= MAX_PANTOGRAPHS:
        raise cm.ParameterError(f"--pantographs must be in [1, {MAX_PANTOGRAPHS}] (got {n})")
    if a.offsets is not None:
        if a.separation_m is not None:
            raise cm.ParameterError("give either --offsets or --separation-m, not both")
        if n is not None and len(a.offsets) != n:
            raise cm.ParameterError(f"--offsets must give {n} distances for --pantographs {n}, the last 0 "
                                    f"(got {len(a.offsets)})")
        try:
            return cm.check_offsets(a.offsets)
        except cm.ParameterError as exc:
            raise cm.ParameterError(str(exc).replace("parameter 'offsets'", "--offsets")) from None
    n = 1 if n is None else n
    if n == 1:
        if a.separation_m is not None:
            raise cm.ParameterError("--separation-m needs --pantographs 2 or more")
        return (0.0,)
    if a.separation_m is None:
        raise cm.ParameterError(f"--separation-m or --offsets is required with --pantographs {n} (valid: > 0 m)")
    if not np.isfinite(a.separation_m) or a.separation_m <= 0:
        raise cm.ParameterError(f"--separation-m must be > 0 m for {n} pantographs (got {a.separation_m:g})")
    return cm.contact_offsets(n, a.separation_m)


def cmd_steady(a) -> int:
    params = _string_params(a)
    v = _speed(a)
    if v <= 0:
        raise cm.ParameterError(f"--speed-kmh must be > 0 km/h for a steady run (got {a.speed_kmh:g})")
    offsets = _offsets(a)
    if not np.isfinite(a.fmax_hz) or a.fmax_hz <= 0 or a.fmax_hz > MAX_FREQ_HZ:
        raise cm.ParameterError(f"--fmax-hz must be in (0, {MAX_FREQ_HZ:g}] Hz (got {a.fmax_hz:g})")
    if a.mean_force is not None and not 0 <= a.mean_force <= MAX_STATIC_UPLIFT:
        raise cm.ParameterError(f"--mean-force must be in [0, {MAX_STATIC_UPLIFT:g}] N (got {a.mean_force:g})")
    profile = _profile(a)
    Hp = _pantograph(a)
    Fm = float(cm.max_mean_contact_force(a.speed_kmh)) if a.mean_force is None else a.mean_force
    res = cm.steady_contact_forces(profile, v, params, Hp, offsets=offsets, mean_force=Fm, f_max_hz=a.fmax_hz)
    n = len(offsets)
    out = {
        "speed_kmh": a.speed_kmh, "pantographs": n,
        "separation_m": res.separation, "offsets_m": list(offsets),
        "mean_force_N": Fm, "f_max_hz": a.fmax_hz, "span_length_m": profile.span_length,
        "parameters": params.to_dict(), "pantograph": Hp.params.to_dict(),
        "sigma_definition": "ideal low-pass: the harmonics below f_max (Eq. 45)",
        "statistics": res.statistics(),
        "harmonics": [
            {"n": int(n), "f_hz": float(w / (2 * np.pi)), "Z_m": cx(z),
             "F_N": [cx(F) for F in res.F[:, j]]}
            for j, (n, w, z) in enumerate(zip(res.n, res.omega, res.Z))
        ],
    }
    if n > 1:
        out["interference"] = cm.interference_matrix(res, params, Hp)
    if not np.all(np.isfinite(res.F)):
        raise cm.ParameterError("the contact forces are not finite: the inputs are out of the "
                                "model's numerical range")
    if a.out:
        out["files"] = _write_steady_outputs(out_dir(a.out), res, profile, out)
    if a.json:
        print(json.dumps(out, allow_nan=False))
    else:
        where = "" if n == 1 else " at " + ", ".join(f"{d:g}" for d in offsets) + " m ahead of the trailing one"
        print(f"steady contact force, {n} pantograph(s){where}, {a.speed_kmh:g} km/h, "
              f"F_m = {Fm:.1f} N, {len(res.n)} harmonics below {a.fmax_hz:g} Hz (sigma: ideal low-pass)")
        for s in out["statistics"]:
            print(f"  {s['pantograph']:>12}: sigma = {s['std']:.3f} N, mean+3sigma = {s['stat_max']:.1f} N, "
                  f"mean-3sigma = {s['stat_min']:.1f} N")
        if n > 1:
            _print_interference(out["interference"])
        if a.out:
            print(f"  wrote {', '.join(out['files'])} to {a.out}")
    return 0


def _print_interference(m: dict) -> None:
    """The interference table: sigma of the force each pantograph's wave makes at each other."""
    labels = m["labels"]
    print("  interference: sigma [N] of the force at the row's pantograph from the column's wave "
          "(% of the row's single-operation sigma)")
    print("  " + " " * 14 + "".join(f"{lab:>20}" for lab in labels))
    for lab, row, pct in zip(labels, m["sigma_interference_N"], m["interference_pct_of_single"]):
        cells = "".join(f"{'-':>20}" if p == 0 else f"{s:>11.2f} ({p:5.1f} %)" for s, p in zip(row, pct))
        print(f"  {lab:>12}: {cells}")
    print("  single operation: " + ", ".join(f"{s:.2f}" for s in m["sigma_single_N"]) + " N")


def _write_steady_outputs(out: Path, res, profile, summary) -> list[str]:
    plt = pyplot()

    x = np.linspace(0.0, 2 * profile.span_length, 2001)
    t = x / res.speed
    F = res.time_history(t)
    header = "x_m," + ",".join(f"F_{lab.replace(' ', '_')}_N" for lab in res.labels)
    np.savetxt(out / "contact_force.csv", np.column_stack([x, F.T]), delimiter=",",
               header=header, comments="", fmt="%.9g")
    fig, ax = plt.subplots(2, 1, figsize=(7, 5.5), layout="constrained", sharex=True)
    ax[0].plot(x, 1e3 * profile.evaluate(x), color="k")
    ax[0].set_ylabel("z0 [mm]")
    ax[0].set_title(f"Steady contact force (ASM2), {res.speed * 3.6:g} km/h")
    for lab, f, s in zip(res.labels, F, res.sigma):
        ax[1].plot(x, f, label=f"{lab}: σ = {s:.2f} N")
    ax[1].set_xlabel("position of the (trailing) pantograph x = v t [m]")
    ax[1].set_ylabel(f"F [N], < {res.f_max_hz:g} Hz")
    ax[1].legend(fontsize=8)
    fig.savefig(out / "contact_force.png", dpi=120)
    plt.close(fig)
    (out / "steady.json").write_text(json.dumps(summary, indent=2))
    return ["contact_force.csv", "contact_force.png", "steady.json"]


def cmd_analytic_demo(a) -> int:
    from .analytic_demo import run_analytic_demo

    out = out_dir(a.out)
    s = run_analytic_demo(out)
    f17 = s["fig17"]
    print(f"analytic demo written to {out}/: {', '.join(s['figures'])}, summary.json")
    print(f"  k from k_z = 2538.7 N/m: {s['support_stiffness_from_kz_2538.7']:.2f} N/m^2; "
          f"v_c = {s['critical_speed_m_per_s']:.1f} m/s; lambda(10 Hz, v=0) = {s['wavelength_10Hz_v0_m']:.2f} m")
    print("  L_min (Eq. 49) at 300 km/h, 10 Hz: " + ", ".join(f"{x:.1f}" for x in f17["L_min_eq49_m"])
          + f" m (within {f17['max_gap_m']:.2f} m of the exact minima)")
    return 0
