"""The ``pcosim`` command line.

    pcosim demo [--out DIR]                    the main job: the ASM2 single-pantograph scenario
    pcosim build [--force] [--dir DIR]         build the FMUs (only those whose sources changed)
    pcosim run SCENARIO.toml --out DIR         run a co-simulation scenario
    pcosim analytic receptance ...             poles and receptances of ASM2 (JSON)
    pcosim analytic steady ...                 steady contact forces and sigma (Eqs. 24-30, 45)
    pcosim analytic demo [--out DIR]           the paper's Figs. 4, 9, 17 and a JSON summary
    pcosim fe static --design D --out DIR      initial configuration and k_z of a catenary design
    pcosim paper --out DIR                     the seed paper's FE figures beside ASM2

Bad input ends with a one-line message naming the parameter, its value and the valid
range, and exit status 2.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

import catenary_model as cm
import pantograph_model as pm

__all__ = ["main", "build_parser"]


def _cx(z) -> list[float]:
    z = complex(z)
    return [z.real, z.imag]


def _add_string_options(p: argparse.ArgumentParser) -> None:
    d = cm.SEED_ASM2
    g = p.add_argument_group("ASM2 string (defaults: the paper's fitted values)")
    g.add_argument("--tension", type=float, default=d.T, metavar="N", help=f"T [N] (default {d.T:g})")
    g.add_argument("--support-stiffness", type=float, default=d.k, metavar="N_per_m2",
                   help=f"k [N/m^2] (default {d.k:g})")
    g.add_argument("--density", type=float, default=d.mu, metavar="KG_PER_M",
                   help=f"mu [kg/m] (default {d.mu:g})")
    g.add_argument("--alpha", type=float, default=d.alpha, metavar="A",
                   help=f"Rayleigh alpha [1/s] (default {d.alpha:g})")
    g.add_argument("--beta", type=float, default=d.beta, metavar="B",
                   help=f"Rayleigh beta [s] (default {d.beta:g})")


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
MAX_HARMONIC = 20_000


def _speed(a) -> float:
    v = a.speed_kmh
    if not np.isfinite(v) or v < 0 or v > MAX_SPEED_KMH:
        raise cm.ParameterError(f"--speed-kmh must be in [0, {MAX_SPEED_KMH:g}] km/h (got {v:g})")
    return v / 3.6


def _cmd_receptance(a) -> int:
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
        "poles": [_cx(k) for k in kap],
        "H11": _cx(h11), "H12": _cx(h12), "H21": _cx(h21),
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


def _parse_harmonic(text: str):
    parts = text.split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        n = int(parts[0])
        amp = float(parts[1]) * 1e-3
        ph = np.deg2rad(float(parts[2])) if len(parts) == 3 else 0.0
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--harmonic must be N:AMPLITUDE_MM[:PHASE_DEG], e.g. 7:3.5:90 (got {text!r})") from None
    if not 1 <= n <= MAX_HARMONIC:
        raise argparse.ArgumentTypeError(f"--harmonic number must be in 1..{MAX_HARMONIC} (got {n})")
    if not (np.isfinite(amp) and abs(amp) <= 1.0 and np.isfinite(ph)):
        raise argparse.ArgumentTypeError(
            f"--harmonic amplitude must be finite and at most 1000 mm, phase finite (got {text!r})")
    return n, amp * np.exp(1j * ph)


def _profile(a) -> cm.HeightProfile:
    if a.profile and a.harmonic:
        raise cm.ParameterError("give either --profile FILE or --harmonic, not both")
    if a.profile:
        return cm.read_profile(a.profile, span_length=a.span_m)
    if a.harmonic:
        span = 65.0 if a.span_m is None else a.span_m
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
        return cm.harmonic_profile(span, amps, samples=int(max(520, 4 * max(amps) + 8, needed)))
    raise cm.ParameterError("give the initial height: --profile FILE or --harmonic N:AMP_MM[:PHASE_DEG]")


def _pantograph(a) -> pm.LumpedPantograph:
    params = pm.PantographParameters.from_toml(a.pantograph) if a.pantograph else pm.SEED_PANTOGRAPH
    return pm.LumpedPantograph(params)


def _cmd_steady(a) -> int:
    params = _string_params(a)
    v = _speed(a)
    if v <= 0:
        raise cm.ParameterError(f"--speed-kmh must be > 0 km/h for a steady run (got {a.speed_kmh:g})")
    if a.pantographs == 2:
        if a.separation_m is None:
            raise cm.ParameterError("--separation-m is required with --pantographs 2 (valid: > 0 m)")
        if not np.isfinite(a.separation_m) or a.separation_m <= 0:
            raise cm.ParameterError(f"--separation-m must be > 0 m for two pantographs (got {a.separation_m:g})")
    if not np.isfinite(a.fmax_hz) or a.fmax_hz <= 0 or a.fmax_hz > MAX_FREQ_HZ:
        raise cm.ParameterError(f"--fmax-hz must be in (0, {MAX_FREQ_HZ:g}] Hz (got {a.fmax_hz:g})")
    if a.mean_force is not None and not np.isfinite(a.mean_force):
        raise cm.ParameterError(f"--mean-force must be a finite force in N (got {a.mean_force:g})")
    profile = _profile(a)
    Hp = _pantograph(a)
    Fm = float(cm.max_mean_contact_force(a.speed_kmh)) if a.mean_force is None else a.mean_force
    res = cm.steady_contact_forces(profile, v, params, Hp,
                                   separation=a.separation_m if a.pantographs == 2 else None,
                                   mean_force=Fm, f_max_hz=a.fmax_hz)
    out = {
        "speed_kmh": a.speed_kmh, "pantographs": a.pantographs,
        "separation_m": a.separation_m if a.pantographs == 2 else None,
        "mean_force_N": Fm, "f_max_hz": a.fmax_hz, "span_length_m": profile.span_length,
        "parameters": params.to_dict(), "pantograph": Hp.params.to_dict(),
        "statistics": res.statistics(),
        "harmonics": [
            {"n": int(n), "f_hz": float(w / (2 * np.pi)), "Z_m": _cx(z),
             "F_N": [_cx(F) for F in res.F[:, j]]}
            for j, (n, w, z) in enumerate(zip(res.n, res.omega, res.Z))
        ],
    }
    if not np.all(np.isfinite(res.F)):
        raise cm.ParameterError("the contact forces are not finite: the inputs are out of the "
                                "model's numerical range")
    if a.out:
        out["files"] = _write_steady_outputs(_out_dir(a.out), res, profile, out)
    if a.json:
        print(json.dumps(out, allow_nan=False))
    else:
        print(f"steady contact force, {a.pantographs} pantograph(s), {a.speed_kmh:g} km/h, "
              f"F_m = {Fm:.1f} N, {len(res.n)} harmonics below {a.fmax_hz:g} Hz")
        for s in out["statistics"]:
            print(f"  {s['pantograph']:>8}: sigma = {s['std']:.3f} N, mean+3sigma = {s['stat_max']:.1f} N, "
                  f"mean-3sigma = {s['stat_min']:.1f} N")
        if a.out:
            print(f"  wrote {', '.join(out['files'])} to {a.out}")
    return 0


def _out_dir(path: str) -> Path:
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise cm.ParameterError(f"--out '{out}' exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise cm.ParameterError(f"--out '{out}' cannot be created: {exc.strerror}") from None
    return out


def _write_steady_outputs(out: Path, res, profile, summary) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.linspace(0.0, 2 * profile.span_length, 2001)
    t = x / res.speed
    F = res.time_history(t)
    header = "x_m," + ",".join(f"F_{lab}_N" for lab in res.labels)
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


def _parse_set(items) -> dict:
    out = {}
    for item in items or []:
        if "=" not in item or "." not in item.split("=", 1)[0]:
            raise cm.ParameterError(f"--set must be instance.parameter=value (got {item!r})")
        key, text = item.split("=", 1)
        low = text.strip().lower()
        if low in ("true", "false"):
            value = low == "true"
        else:
            try:
                value = int(text) if text.strip().lstrip("+-").isdigit() else float(text)
            except ValueError:
                value = text
        out[key.strip()] = value
    return out


def _cmd_build(a) -> int:
    from .build import build_fmus
    build_fmus(a.dir, force=a.force)
    return 0


def _run_and_report(scenario_path, a, out: Path) -> int:
    from .fmi import FmuError
    from .run import run_scenario
    from .system import ScenarioError, load_scenario

    try:
        sc = load_scenario(scenario_path)
        if getattr(a, "set", None):
            sc = sc.with_parameters(_parse_set(a.set))
        changes = {k: v for k, v in (("algorithm", getattr(a, "algorithm", None)),
                                     ("step", getattr(a, "step", None)),
                                     ("stop_time", getattr(a, "stop_time", None))) if v is not None}
        if changes:
            sc = sc.with_run(**changes)
        res = run_scenario(sc, out_dir=out, build_dir=getattr(a, "build_dir", None),
                           progress=None if not getattr(a, "no_progress", False) else False)
    except (ScenarioError, FmuError) as exc:
        raise cm.ParameterError(str(exc)) from None
    s = res.summary
    print(f"{s['title'] or scenario_path}: {s['status']}, {s['steps']} steps of {sc.run.step:g} s "
          f"({s['settings']['algorithm']}), {s['wall_time_s']:.1f} s wall, "
          f"{(s['real_time_factor'] or 0):.1f}x real time")
    for name, st in res.statistics.items():
        if "std" in st:
            print(f"  {name:>10}: mean {st['mean']:.1f} N, std {st['std']:.2f} N, max {st['max']:.1f} N, "
                  f"min {st['min']:.1f} N, contact loss {st['contact_loss_pct']:.2f} %"
                  + (f", steady-arm uplift max {1e3 * st['uplift_max_m']:.1f} mm"
                     if st.get("uplift_max_m") is not None else ""))
            wc = st.get("window_check")
            if wc:
                print(f"  {'':>10}  window: one more span left out moves std by "
                      f"{wc['one_more_span_at_start_pct']:+.2f} % (start), {wc['one_more_span_at_end_pct']:+.2f} % "
                      f"(end), {wc['one_more_span_at_both_pct']:+.2f} % (both)"
                      + ("" if wc["under_1_pct"] else "  -- over 1 %: lengthen the line or shorten the window"))
    print(f"  wrote {', '.join(s.get('files', []))} to {out}")
    if res.outcome.status == "failed":
        print(f"pcosim: error: {res.outcome.message} (recorded data kept)", file=sys.stderr)
        return 1
    if res.outcome.status == "interrupted":
        print(f"pcosim: {res.outcome.message} (recorded data kept)", file=sys.stderr)
        return 130
    return 0


def _cmd_run(a) -> int:
    return _run_and_report(a.scenario, a, _out_dir(a.out))


def _cmd_demo(a) -> int:
    from .build import REPO_ROOT
    return _run_and_report(REPO_ROOT / "scenarios" / "asm2_single.toml", a, _out_dir(a.out))


def _cmd_analytic_demo(a) -> int:
    from .analytic_demo import run_analytic_demo

    out = _out_dir(a.out)
    s = run_analytic_demo(out)
    f17 = s["fig17"]
    print(f"analytic demo written to {out}/: {', '.join(s['figures'])}, summary.json")
    print(f"  k from k_z = 2538.7 N/m: {s['support_stiffness_from_kz_2538.7']:.2f} N/m^2; "
          f"v_c = {s['critical_speed_m_per_s']:.1f} m/s; lambda(10 Hz, v=0) = {s['wavelength_10Hz_v0_m']:.2f} m")
    print("  L_min (Eq. 49) at 300 km/h, 10 Hz: " + ", ".join(f"{x:.1f}" for x in f17["L_min_eq49_m"])
          + f" m (within {f17['max_gap_m']:.2f} m of the exact minima)")
    return 0


def _cmd_fe_static(a) -> int:
    from .fe_static_cli import fe_static
    out = _out_dir(a.out)
    s = fe_static(a.design, out, a.mesh_size)
    k = s["kz"]
    print(f"design '{s['design']}' ({s['spans']} spans of {s['span_length_m']:g} m, {s['n_dof']} dofs): "
          f"k_z mean {k['mean_N_per_m']:.1f} N/m ({k['min_N_per_m']:.1f}-{k['max_N_per_m']:.1f}), "
          f"ASM2 k = {k['asm2_k_N_per_m2']:.3f} N/m2; z0 {s['z0']['min_m']:.4f}-{s['z0']['max_m']:.4f} m"
          + (f"; droppers in tension (min {s['dropper_tension_min_N']:.1f} N)" if "dropper_tension_min_N" in s else ""))
    print(f"  wrote {', '.join(s['files'])} to {out}")
    return 0


def _cmd_paper(a) -> int:
    from .paper import JOBS_RANGE, MESH_SIZE_RANGE, PARTS, write_paper

    lo, hi = MESH_SIZE_RANGE
    if not np.isfinite(a.mesh_size) or not lo < a.mesh_size <= hi:
        raise cm.ParameterError(f"--mesh-size must be in ({lo:g}, {hi:g}] m (got {a.mesh_size:g})")
    parts = [p.strip() for p in a.parts.split(",")]
    if not all(p in PARTS for p in parts) or len(set(parts)) != len(parts):
        raise cm.ParameterError(f"--parts must be a comma-separated list of {', '.join(PARTS)} "
                                f"(got '{a.parts}')")
    jlo, jhi = JOBS_RANGE
    if not jlo <= a.jobs <= jhi:
        raise cm.ParameterError(f"--jobs must be in [{jlo}, {jhi}] (got {a.jobs})")
    out = _out_dir(a.out)
    doc = write_paper(out, parts=parts, mesh_size=a.mesh_size, progress=not a.no_progress,
                      jobs=a.jobs, quick=a.quick)

    def fmt(v) -> str:
        if v is None:
            return "-"
        if isinstance(v, list):
            return ", ".join(map(str, v))
        return str(v) if isinstance(v, (str, int)) else f"{v:.5g}"

    def table(checks) -> None:
        print(f"  {'quantity':<32} {'ours':>10} {'paper':>10}  {'target':<28} ok")
        for c in checks:
            ok = "-" if c["pass"] is None else "yes" if c["pass"] else "NO"
            print(f"  {c['quantity']:<32} {fmt(c['ours']):>10} {fmt(c['paper']):>10}  {c['target']:<28} {ok}")

    if "static" in parts:
        s = doc["static"]
        print(f"paper, static part (seed line, mesh {a.mesh_size:g} m, {s['timings']['total_s']:.1f} s): "
              f"{', '.join(s['figures'] + s['files'])}, paper.json in {out}/")
        table(s["checks"])
    if "dynamic" in parts:
        d = doc["dynamic"]
        tm = d["timings"]
        print(f"paper, dynamic part (seed line, mesh {a.mesh_size:g} m, {a.jobs} job(s)"
              f"{', quick' if a.quick else ''}, {tm['total_s']:.1f} s): {', '.join(d['figures'])}, "
              f"paper.json in {out}/")
        f16 = d["fig16"]
        print(f"  {'v [km/h]':>8} {'F_m [N]':>8} {'sigma FE':>9} {'ASM2 ours':>9} {'ASM2 paper':>10} "
              f"{'FE/ASM2':>8} {'loss %':>7} {'window':>7} {'wall s':>7}")
        for i, v in enumerate(f16["speed_kmh"]):
            r = f16["fe_runs"][i]
            wc = r.get("window_check") or {}
            print(f"  {v:>8} {f16['F_mean_N'][i]:>8.1f} {fmt(f16['sigma_fe_N'][i]):>9} "
                  f"{f16['sigma_asm2_N'][i]:>9.3f} {f16['sigma_asm2_paper_values_N'][i]:>10.3f} "
                  f"{fmt(f16['ratio_fe_to_asm2'][i]):>8} {fmt(r.get('contact_loss_pct')):>7} "
                  f"{'<1 %' if wc.get('under_1_pct') else '-':>7} {fmt(r.get('wall_s')):>7}")
        print(f"  Figs 14-15 (span {fmt(d['settings']['fig15_span_m'][0])}-{fmt(d['settings']['fig15_span_m'][1])} m):")
        print(f"  {'v [km/h]':>8} {'sigma_n FE':>10} {'sigma ASM2':>10} {'mean/F_m-1':>10} {'corr':>6} "
              f"{'best shift m':>12} {'corr there':>10}")
        for v, g in d["fig15"].items():
            h = d["fig14"][v]
            print(f"  {v:>8} {h['sigma_fe_from_harmonics_N']:>10.5g} {h['sigma_asm2_N']:>10.5g} "
                  f"{g['mean_fe_rel_to_F_mean']:>10.2%} {fmt(g['correlation_fe_asm2']):>6} "
                  f"{g['best_shift_m']:>12g} {fmt(g['correlation_at_best_shift']):>10}")
        print(f"  Fig 18 (trailing pantograph, L = {fmt(d['settings']['separations_m'][0])}-"
              f"{fmt(d['settings']['separations_m'][-1])} m, {len(d['settings']['separations_m'])} values):")
        print(f"  {'v [km/h]':>8} {'mean FE':>9} {'mean ASM2':>9} {'FE/ASM2':>8} {'corr':>6} "
              f"{'L min FE':>8} {'L min ASM2':>10}")
        for v, g in d["fig18"].items():
            fe = [s for s in g["sigma_fe_trailing_N"] if s is not None]
            print(f"  {v:>8} {fmt(float(np.mean(fe)) if fe else None):>9} {float(np.mean(g['sigma_asm2_N'])):>9.5g} "
                  f"{fmt(g['mean_ratio_fe_to_asm2']):>8} {fmt(g['correlation_fe_asm2']):>6} "
                  f"{fmt(g['fe_L_of_min_sigma_m']):>8} {fmt(g['asm2_L_of_min_sigma_at_fe_points_m']):>10}")
        table(d["checks"])
        print(f"  runs: {tm['runs_elapsed_s']:.0f} s elapsed on {a.jobs} job(s) (co-simulations "
              f"{tm['cosim_wall_sum_s']:.0f} s, monolithic {tm['monolithic_wall_sum_s']:.0f} s of worker time; "
              f"load average at start {tm['load_average_at_start'][0]:.2f})")
    return 0


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line (with where to look for help) and exit status 2."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="pcosim", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    demo = sub.add_parser("demo", help="the main job: build the FMUs and co-simulate the ASM2 "
                                       "single-pantograph scenario at 300 km/h")
    demo.add_argument("--out", default="results/demo", help="output folder (default results/demo)")
    demo.add_argument("--no-progress", action="store_true", help="no progress bar")
    demo.set_defaults(func=_cmd_demo)

    build = sub.add_parser("build", help="build the FMUs with pythonfmu (only what changed)")
    build.add_argument("--dir", default=None, help="output folder (default fmus/build)")
    build.add_argument("--force", action="store_true", help="rebuild even if up to date")
    build.set_defaults(func=_cmd_build)

    run = sub.add_parser("run", help="run a co-simulation scenario (TOML)")
    run.add_argument("scenario", help="scenario file, e.g. scenarios/asm2_single.toml")
    run.add_argument("--out", required=True, help="output folder for results, summary and plots")
    run.add_argument("--set", action="append", metavar="INSTANCE.PARAM=VALUE",
                     help="override a parameter (repeatable)")
    run.add_argument("--algorithm", choices=("jacobi", "gauss-seidel", "iterative"), default=None)
    run.add_argument("--step", type=float, default=None, help="communication step [s]")
    run.add_argument("--stop-time", type=float, default=None, help="simulated time [s]")
    run.add_argument("--build-dir", default=None, help="where the built FMUs are (default fmus/build)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.set_defaults(func=_cmd_run)

    ana = sub.add_parser("analytic", help="closed-form ASM2 computations")
    asub = ana.add_subparsers(dest="analytic_command", required=True, metavar="SUBCOMMAND")

    rec = asub.add_parser("receptance", help="poles and receptances H11, H12, H21 at one (v, f, L)")
    rec.add_argument("--speed-kmh", type=float, required=True, help="v [km/h], >= 0")
    rec.add_argument("--freq-hz", type=float, required=True, help="Omega/(2 pi) [Hz], any real value")
    rec.add_argument("--separation-m", type=float, default=0.0, help="L [m], >= 0 (default 0)")
    _add_string_options(rec)
    rec.add_argument("--json", action="store_true", help="print one JSON object")
    rec.set_defaults(func=_cmd_receptance)

    st = asub.add_parser("steady", help="steady contact forces and sigma of one or two pantographs")
    st.add_argument("--speed-kmh", type=float, required=True, help="v [km/h], > 0")
    st.add_argument("--profile", help="initial contact-wire height over one span (x [m], z [m] columns)")
    st.add_argument("--harmonic", type=_parse_harmonic, action="append",
                    metavar="N:AMP_MM[:PHASE_DEG]", help="a harmonic of the height instead of a file (repeatable)")
    st.add_argument("--span-m", type=float, default=None,
                    help="span length [m] (default: from the profile file, or 65 with --harmonic)")
    st.add_argument("--pantographs", type=int, choices=(1, 2), default=1)
    st.add_argument("--separation-m", type=float, default=None, help="L [m] > 0 between the pantographs")
    st.add_argument("--mean-force", type=float, default=None,
                    help="F_m [N] (default: 0.00097 v^2 + 70, Eq. 41); does not change sigma")
    st.add_argument("--fmax-hz", type=float, default=20.0, help="harmonics kept, Omega_n < 2 pi fmax (default 20)")
    st.add_argument("--pantograph", help="TOML file with a [pantograph] table (m, c, k, k_h); default: seed 3-mass")
    _add_string_options(st)
    st.add_argument("--out", help="also write contact_force.csv/.png and steady.json to this folder")
    st.add_argument("--json", action="store_true", help="print one JSON object")
    st.set_defaults(func=_cmd_steady)

    ad = asub.add_parser("demo", help="the paper's Figs. 4, 9, 17 as PNG plus summary.json")
    ad.add_argument("--out", default="results/analytic_demo", help="output folder (default results/analytic_demo)")
    ad.set_defaults(func=_cmd_analytic_demo)

    fe = sub.add_parser("fe", help="finite-element catenary analyses")
    fsub = fe.add_subparsers(dest="fe_command", required=True, metavar="SUBCOMMAND")
    fst = fsub.add_parser("static", help="initial configuration (z0 profile, wire shapes, droppers) and "
                                         "k_z of a design, CSV/TXT, PNG and fe_static.json")
    fst.add_argument("--design", default="seed", help="a preset (seed, uniform_string, en50318_2002) or a "
                                                       "design TOML file (default seed)")
    fst.add_argument("--out", required=True, help="output folder")
    fst.add_argument("--mesh-size", type=float, default=0.5, metavar="M",
                     help="largest element length [m], in [0.01, 5] (default 0.5)")
    fst.set_defaults(func=_cmd_fe_static)

    pap = sub.add_parser("paper", help="the seed paper's FE figures beside ASM2 (static part: Figs. 7, 8, "
                                       "10-13, Table 1; dynamic part: Figs. 14-16, 18), PNG and paper.json")
    pap.add_argument("--out", required=True, help="output folder")
    pap.add_argument("--parts", default="static,dynamic", metavar="LIST",
                     help="comma-separated parts to compute (default static,dynamic; others kept in paper.json)")
    pap.add_argument("--mesh-size", type=float, default=0.5, metavar="M",
                     help="FE element length [m], in (0, 5] (default 0.5)")
    pap.add_argument("--jobs", type=int, default=2, metavar="N",
                     help="worker processes for the dynamic part's FE runs (default 2)")
    pap.add_argument("--quick", action="store_true",
                     help="dynamic part: 3 speeds and 2 separations only (a check, not the figures)")
    pap.add_argument("--no-progress", action="store_true", help="no progress bar")
    pap.set_defaults(func=_cmd_paper)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with np.errstate(all="ignore"):  # numerical range problems are reported, not warned
            return int(args.func(args) or 0)
    except (cm.ParameterError, pm.ParameterError) as exc:
        print(f"pcosim: error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, OSError, np.linalg.LinAlgError, MemoryError) as exc:
        if isinstance(exc, BrokenPipeError):  # e.g. `pcosim ... | head`
            sys.stderr.close()
            return 0
        # Anything not anticipated above is still the input's fault, never a traceback.
        print(f"pcosim: error: {type(exc).__name__}: {exc}".splitlines()[0], file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pcosim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
