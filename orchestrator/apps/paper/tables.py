"""The tables of ``pcosim paper``: the comparison rows of each part and the dynamic part's
per-figure tables, formatted from the parts' numbers (the same dicts paper.json holds)."""
from __future__ import annotations

import numpy as np

from catenary_model.fe import check_mesh_size
from pcosim_base import ParameterError

from ..common import out_dir
from ..study import check_workers
from .parts import PARTS, write_paper
from .reference import JOBS_RANGE

__all__ = ["fmt", "check_table", "static_tables", "dynamic_tables", "cmd_paper"]


def fmt(v) -> str:
    """A value of paper.json as table text."""
    if v is None:
        return "-"
    if isinstance(v, list):
        return ", ".join(map(str, v))
    return str(v) if isinstance(v, (str, int)) else f"{v:.5g}"


def check_table(checks) -> list[str]:
    """The comparison rows of a part (its ``checks`` in paper.json) as lines of text."""
    w = max([32] + [len(c["quantity"]) for c in checks])
    lines = [f"  {'quantity':<{w}} {'ours':>10} {'paper':>10}  {'target':<28} ok"]
    for c in checks:
        ok = "-" if c["pass"] is None else "yes" if c["pass"] else "NO"
        lines.append(f"  {c['quantity']:<{w}} {fmt(c['ours']):>10} {fmt(c['paper']):>10}  {c['target']:<28} {ok}")
    return lines


def static_tables(s: dict, mesh_size: float, folder) -> list[str]:
    """The static part's summary line and comparison table, from its numbers ``s``."""
    lines = []
    lines.append(f"paper, static part (seed line, mesh {mesh_size:g} m, {s['timings']['total_s']:.1f} s): "
                 f"{', '.join(s['figures'] + s['files'])}, paper.json in {folder}/")
    lines += check_table(s["checks"])
    return lines


def dynamic_tables(d: dict, mesh_size: float, quick: bool, folder) -> list[str]:
    """The dynamic part's summary, its Fig. 16, 14-15 and 18 tables and its comparison table,
    from its numbers ``d``."""
    lines = []
    tm = d["timings"]
    workers = f"{d['settings']['jobs']} {d['settings']['executor']} worker(s)"
    lines.append(f"paper, dynamic part (seed line, mesh {mesh_size:g} m, {workers}"
                 f"{', quick' if quick else ''}, {tm['total_s']:.1f} s): {', '.join(d['figures'])}, "
                 f"paper.json in {folder}/")
    f16 = d["fig16"]
    lines.append(f"  Fig 16, sigma [N] as {f16['sigma_definition']}; bw: after the 20 Hz Butterworth")
    lines.append(f"  {'v [km/h]':>8} {'F_m [N]':>8} {'sigma FE':>9} {'ASM2 ours':>9} {'ASM2 paper':>10} "
                 f"{'FE/ASM2':>8} {'FE bw':>8} {'ASM2 bw':>8} {'ratio bw':>8} {'loss %':>7} {'window':>7} "
                 f"{'wall s':>7}")
    for i, v in enumerate(f16["speed_kmh"]):
        r = f16["fe_runs"][i]
        wc = r.get("window_check") or {}
        lines.append(f"  {v:>8} {f16['F_mean_N'][i]:>8.1f} {fmt(f16['sigma_fe_N'][i]):>9} "
                     f"{f16['sigma_asm2_N'][i]:>9.3f} {f16['sigma_asm2_paper_values_N'][i]:>10.3f} "
                     f"{fmt(f16['ratio_fe_to_asm2'][i]):>8} {fmt(f16['sigma_fe_butterworth_N'][i]):>8} "
                     f"{f16['sigma_asm2_butterworth_N'][i]:>8.3f} {fmt(f16['ratio_fe_to_asm2_butterworth'][i]):>8} "
                     f"{fmt(r.get('contact_loss_pct')):>7} "
                     f"{'<1 %' if wc.get('under_1_pct') else '-':>7} {fmt(r.get('wall_s')):>7}")
    levels = sorted(f16["levels"].values(), key=lambda lv: lv["share_of_F_m"])
    lines.append("  Fig 16, sigma FE (FE/ASM2) at each share of F_m:")
    heads = [f"{100 * lv['share_of_F_m']:g} %" for lv in levels]
    lines.append(f"  {'v [km/h]':>8} " + " ".join(f"{h:>16}" for h in heads))
    for i, v in enumerate(f16["speed_kmh"]):
        cells = [f"{fmt(lv['sigma_fe_ideal_N'][i])} ({fmt(lv['ratio_fe_to_asm2_ideal'][i])})"
                 if lv["sigma_fe_ideal_N"][i] is not None else "-" for lv in levels]
        lines.append(f"  {v:>8} " + " ".join(f"{c:>16}" for c in cells))
    lines.append(f"  Figs 14-15 (span {fmt(d['settings']['fig15_span_m'][0])}-{fmt(d['settings']['fig15_span_m'][1])} m):")
    lines.append(f"  {'v [km/h]':>8} {'sigma_n FE':>10} {'sigma ASM2':>10} {'mean/F_m-1':>10} {'corr':>6} "
                 f"{'best shift m':>12} {'corr there':>10}")
    for v, g in d["fig15"].items():
        h = d["fig14"][v]
        lines.append(f"  {v:>8} {h['sigma_fe_from_harmonics_N']:>10.5g} {h['sigma_asm2_N']:>10.5g} "
                     f"{g['mean_fe_rel_to_F_mean']:>10.2%} {fmt(g['correlation_fe_asm2']):>6} "
                     f"{g['best_shift_m']:>12g} {fmt(g['correlation_at_best_shift']):>10}")
    lines.append(f"  Fig 18 (trailing pantograph, L = {fmt(d['settings']['separations_m'][0])}-"
                 f"{fmt(d['settings']['separations_m'][-1])} m, {len(d['settings']['separations_m'])} values):")
    lines.append(f"  {'v [km/h]':>8} {'mean FE':>9} {'mean ASM2':>9} {'FE/ASM2':>8} {'corr':>6} "
                 f"{'L min FE':>8} {'L min ASM2':>10}")
    for v, g in d["fig18"].items():
        fe = [s for s in g["sigma_fe_trailing_N"] if s is not None]
        lines.append(f"  {v:>8} {fmt(float(np.mean(fe)) if fe else None):>9} {float(np.mean(g['sigma_asm2_N'])):>9.5g} "
                     f"{fmt(g['mean_ratio_fe_to_asm2']):>8} {fmt(g['correlation_fe_asm2']):>6} "
                     f"{fmt(g['fe_L_of_min_sigma_m']):>8} {fmt(g['asm2_L_of_min_sigma_at_fe_points_m']):>10}")
    lines += check_table(d["checks"])
    lines.append(f"  runs: {tm['runs_elapsed_s']:.0f} s elapsed on {workers} (co-simulations "
                 f"{tm['cosim_wall_sum_s']:.0f} s, monolithic {tm['monolithic_wall_sum_s']:.0f} s of worker time; "
                 f"load average at start {tm['load_average_at_start'][0]:.2f}); the co-simulations' "
                 f"cases in {folder}/{d['settings']['fe_cases_folder']}/")
    return lines


def cmd_paper(a) -> int:
    """``pcosim paper``: check the options, run the parts, print their tables."""
    check_mesh_size(a.mesh_size, "--mesh-size")
    parts = [p.strip() for p in a.parts.split(",")]
    if not all(p in PARTS for p in parts) or len(set(parts)) != len(parts):
        raise ParameterError(f"--parts must be a comma-separated list of {', '.join(PARTS)} "
                             f"(got '{a.parts}')")
    jlo, jhi = JOBS_RANGE
    if not jlo <= a.jobs <= jhi:
        raise ParameterError(f"--jobs must be in [{jlo}, {jhi}] (got {a.jobs})")
    check_workers(a)
    out = out_dir(a.out)
    doc = write_paper(out, parts=parts, mesh_size=a.mesh_size, progress=not a.no_progress,
                      jobs=a.jobs, quick=a.quick, scheduler=a.scheduler, dask_local=a.dask_local)

    if "static" in parts:
        print("\n".join(static_tables(doc["static"], a.mesh_size, out)))
    if "dynamic" in parts:
        print("\n".join(dynamic_tables(doc["dynamic"], a.mesh_size, a.quick, out)))
    return 0
