"""``pcosim demo``, ``pcosim run`` and ``pcosim build``: co-simulation of scenarios."""
from __future__ import annotations

import signal
import sys
from pathlib import Path

from pcosim_base import InputError

from ..build import build_fmus, resolve_fmus
from ..shipped import SCENARIO_DIR
from ..run import run_scenario
from ..ssp import export_ssp, load_system

__all__ = ["cmd_demo", "cmd_run", "cmd_build", "cmd_export", "parse_set", "DEMO_SCENARIO"]

#: The main job's scenario: ASM2 and the seed pantograph at 300 km/h.
DEMO_SCENARIO = SCENARIO_DIR / "asm2_single.toml"


def parse_set(items) -> dict:
    """``--set instance.parameter=value`` items -> {'instance.parameter': value} (bool, int,
    float or text)."""
    out = {}
    for item in items or []:
        if "=" not in item or "." not in item.split("=", 1)[0]:
            raise InputError(f"--set must be instance.parameter=value (got {item!r})")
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


def cmd_build(a) -> int:
    """``pcosim build``; with ``--native`` the native FMUs."""
    if not a.native:
        extra = [o for o in ("fmu", "set", "scenario", "pantograph", "name") if getattr(a, o)] + \
            (["sources_only"] if a.sources_only else [])
        if extra:
            raise InputError(f"--{extra[0].replace('_', '-')} needs --native")
        build_fmus(a.dir, force=a.force)
        return 0
    from ..native import NATIVE_FMUS, export_native, native_scenario
    if a.scenario:
        if a.fmu or a.set or a.pantograph:
            raise InputError("--scenario takes the FMUs and parameters from the scenario: give no --fmu, --set "
                             "or --pantograph with it")
        sc = native_scenario(load_system(a.scenario), a.dir)
        for inst in sc.instances:
            print(f"{inst.name}: {inst.fmu}")
        return 0
    params: dict = {}
    for key, value in parse_set(a.set).items():
        fmu, name = key.split(".", 1)
        params.setdefault(fmu, {})[name] = value
    names = a.fmu or ([] if a.pantograph else list(NATIVE_FMUS))
    unknown = sorted(set(names + list(params)) - set(NATIVE_FMUS) - ({a.name or Path(a.pantograph).stem}
                                                                      if a.pantograph else set()))
    if unknown:
        raise InputError(f"unknown native FMU(s) {unknown}; pcosim exports {sorted(NATIVE_FMUS)} natively "
                         f"(and --pantograph FILE)")
    for n in names:
        print(f"wrote {export_native(n, params.get(n), a.dir, compile=not a.sources_only, force=a.force)}")
    if a.pantograph:
        path = export_native(parameters=params.get(a.name or Path(a.pantograph).stem), out_dir=a.dir,
                             pantograph=a.pantograph, identifier=a.name, compile=not a.sources_only, force=a.force)
        print(f"wrote {path}")
    return 0


def _with_options(sc, a):
    """The scenario with the command line's --set, --algorithm, --step, --stop-time,
    --call-timeout and --no-error-estimate."""
    if getattr(a, "set", None):
        sc = sc.with_parameters(parse_set(a.set))
    changes = {k: getattr(a, k, None) for k in ("algorithm", "step", "stop_time", "call_timeout")}
    changes = {k: v for k, v in changes.items() if v is not None}
    if getattr(a, "no_error_estimate", False):
        changes["error_estimate"] = False
    return sc.with_run(**changes) if changes else sc


def run_and_report(scenario_path, a, out: Path) -> int:
    """Run a scenario with the command line's overrides and print its summary; the exit
    status: 0 completed, 1 an FMU failed mid-run, 128 + the signal when interrupted (130 for
    Ctrl-C, 143 for SIGTERM, 129 for SIGHUP; data kept in every case)."""
    sc = _with_options(load_system(scenario_path), a)
    if getattr(a, "native", False):
        from ..native import native_scenario
        sc = native_scenario(sc)
    res = run_scenario(sc, out_dir=out, build_dir=getattr(a, "build_dir", None),
                       progress=None if not getattr(a, "no_progress", False) else False,
                       started=getattr(a, "started", None))
    s = res.summary
    ad = s.get("adaptive")
    steps = (f"{s['steps']} steps of {ad['smallest_step_s']:.3g}-{ad['largest_step_s']:.3g} s "
             f"({ad['rejected_steps']} rejected)" if ad and ad["smallest_step_s"] is not None
             else f"{s['steps']} steps of {sc.run.step:g} s")
    print(f"{s['title'] or scenario_path}: {s['status']}, {steps} ({s['settings']['algorithm']}), "
          f"stepping {s['wall_time_s']:.2f} s ({(s['real_time_factor'] or 0):.3g}x real time)")
    for name, st in res.statistics.items():
        if "std" in st:
            print(f"  {name:>10}: mean {st['mean']:.1f} N, std {st['std']:.2f} N{_other_sigma(st)}, max {st['max']:.1f} N, "
                  f"min {st['min']:.1f} N, contact loss {st['contact_loss_pct']:.2f} %"
                  + (f", steady-arm uplift max {1e3 * st['uplift_max_m']:.1f} mm"
                     if st.get("uplift_max_m") is not None else ""))
            wc = st.get("window_check")
            if wc:
                print(f"  {'':>10}  window: one more span left out moves std by "
                      f"{wc['one_more_span_at_start_pct']:+.2f} % (start), {wc['one_more_span_at_end_pct']:+.2f} % "
                      f"(end), {wc['one_more_span_at_both_pct']:+.2f} % (both)"
                      + ("" if wc["under_1_pct"] else "  -- over 1 %: lengthen the line or shorten the window"))
            ee = st.get("error_estimate")
            if ee:
                har = (f", largest harmonics {100 * ee['harmonics_rel_max']:.2g} %"
                       if ee["harmonics_rel_max"] is not None else "")
                print(f"  {'':>10}  error estimate of the step and the coupling: std {ee['sigma_N']:.2g} N "
                      f"({100 * (ee['sigma_rel'] or 0):.2g} %){har} (order {ee['order']:g})")
    for line in _closed_form_lines(s.get("closed_form"), out):
        print(line)
    for w in s["warnings"]:
        print(f"pcosim: warning: {w}", file=sys.stderr)
    print(f"  wrote {', '.join(s.get('files', []))} to {out}")
    if s.get("timing"):
        print(timing_line(s["timing"]))
    if res.late_signal:
        print(f"pcosim: {signal.Signals(res.late_signal).name} arrived while the files were written: they were "
              "finished first", file=sys.stderr)
        return 128 + int(res.late_signal)
    if res.outcome.status == "failed":
        print(f"pcosim: error: {res.outcome.message} (recorded data kept)", file=sys.stderr)
        return 1
    if res.outcome.status == "interrupted":  # the shell's convention: 128 + the signal
        print(f"pcosim: {res.outcome.message} (recorded data kept)", file=sys.stderr)
        return 128 + int(res.outcome.signal or 2)
    return 0


def cmd_run(a) -> int:
    """``pcosim run``."""
    return run_and_report(a.scenario, a, Path(a.out))


def cmd_demo(a) -> int:
    """``pcosim demo``: the main job on the shipped defaults."""
    return run_and_report(DEMO_SCENARIO, a, Path(a.out))


def cmd_export(a) -> int:
    """``pcosim export``: a scenario (or SSP archive) as an SSP archive with its FMUs."""
    sc = _with_options(load_system(a.scenario), a)
    if a.native:
        from ..native import native_scenario
        sc = native_scenario(sc)
    out = export_ssp(sc, a.out, paths=resolve_fmus(sc, Path(a.build_dir) if a.build_dir else None))
    print(f"wrote {out} ({len(sc.instances)} components, {len(sc.connections)} connections, "
          f"{out.stat().st_size / 1e6:.1f} MB)")
    return 0


def timing_line(tm: dict | None) -> str:
    """'  time: whole run 3.1 s (6.5x real time): start 1.2 s, set-up 0.2 s, ...'."""
    if not tm:
        return ""
    rt = f" ({tm['real_time_whole_run']:.3g}x real time)" if tm.get("real_time_whole_run") else ""
    how = {"forked": " beside the run", "fresh": " beside the run, in fresh processes",
           "here": " after the run"}.get(tm.get("companion_runs") or "", "")
    return (f"  time: whole run {tm['whole_run_s']:.2f} s{rt}: start {tm['before_s']:.2f} s, set-up "
            f"{tm['setup_s']:.2f} s, stepping {tm['stepping_s']:.2f} s, error estimate {tm['error_estimate_s']:.2f} s"
            f"{how}, evaluation {tm['evaluation_s']:.2f} s, writing {tm['writing_s']:.2f} s")


def _other_sigma(st: dict) -> str:
    """' (Butterworth 4, 20 Hz; ideal: 54.36 N)': which low-pass the std is, and the other one's."""
    f = st.get("filter")
    if not f:
        return ""
    if f["kind"] == "ideal":
        return f" (ideal low-pass {f['cutoff_hz']:g} Hz; Butterworth: {st['std_butterworth']:.2f} N)"
    return f" (Butterworth {f['order']}, {f['cutoff_hz']:g} Hz; ideal: {st['std_ideal']:.2f} N)"


def _closed_form_lines(cf: dict | None, out) -> list[str]:
    """The run's closed-form check in a line or two."""
    if not cf:
        return []
    if not cf.get("applies"):
        return [f"  closed form: not compared: {cf.get('reason', '')}"] if cf.get("reason") else []
    h, sg = cf.get("largest_harmonic_difference") or {}, cf.get("largest_sigma_difference") or {}
    if h.get("value") is None:
        return []
    return [f"  closed form (Eqs. 24-30, 45): largest harmonic difference {100 * h['value']:.2g} % ({h['pantograph']}, "
            f"n = {h['n']}), sigma {100 * abs(sg.get('value') or 0):.2g} %; the table: pcosim check {out}"]
