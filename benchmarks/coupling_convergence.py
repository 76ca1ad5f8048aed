"""Coupling error against the communication step for Jacobi, Gauss-Seidel and iterative
coupling (asm2_single scenario, 300 km/h); prints JSON, writes a table and a plot.

    python benchmarks/coupling_convergence.py [--out results/convergence] [--stop-time 12]

Errors of the steady contact-force harmonics (max over harmonics above 2 % of the largest of
|F_cosim - F| / |F|) and of sigma, against (a) the closed form (Eqs. 24-30) and (b) an
iterative co-simulation at 0.125 ms, which separates the coupling error from the small error
of the fitted receptances. Observed order = log2(error(h) / error(h / 2)).

Each run's own error estimate (its summary's, :mod:`orchestrator.accuracy`) is set beside the
error measured against the 0.125 ms run with the same measures (the largest harmonics of
the run, sigma of the 20 Hz low-passed force): "estimate_ratio" = estimate / measured, and
"within_3x" whether it is within a factor of 3 for both.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from orchestrator.accuracy import force_measures
from orchestrator.build import build_fmus
from orchestrator.run import run_scenario
from orchestrator.apps.closed_form import compare
from orchestrator.plots import pyplot
from orchestrator.scenario import load_scenario
from orchestrator.shipped import SCENARIO_DIR

STEPS = [0.004, 0.002, 0.001, 0.0005, 0.00025]
ALGORITHMS = ["jacobi", "gauss-seidel", "iterative"]


def harmonics(res, t0):
    out, _ = compare(res, t_start=t0)
    (n, got, ref, sig, sig_ref, _mean), = out.values()
    return n, got, ref, sig, sig_ref


def errors(got, ref, sig, sig_ref):
    big = np.abs(ref) > 0.02 * np.abs(ref).max()
    return float(np.max(np.abs(got[big] - ref[big]) / np.abs(ref[big]))), float(abs(sig / sig_ref - 1))


def own_measures(res, span, every=1):
    """The error estimate's measures of a run, at every ``every``-th sample."""
    sc, ev = res.scenario, res.scenario.evaluation
    role = sc.pantographs[0]
    s = slice(None, None, every)
    return force_measures(res.time[s], res.data[role.force][s], res.data[role.position][s], ev.start, ev.end,
                          ev.lowpass_hz, span)


def estimate_check(res, fine, span) -> dict:
    """The run's estimated errors beside those measured against the fine run, both at the
    samples of the coarsest companion run (the estimate's own measures)."""
    est = res.summary["pantographs"][res.scenario.pantographs[0].name]["error_estimate"]
    grid = res.summary["error_estimate"]["steps_s"][-1]
    m = own_measures(res, span, round(grid / res.scenario.run.step))
    fine_m = own_measures(fine, span, round(grid / fine.scenario.run.step))
    idx = [m["n"].index(int(n)) for n in est["harmonics_rel"]]
    h, hf = m["harmonics"][idx], fine_m["harmonics"][idx]
    meas_h = float(np.max(np.abs(h - hf) / np.abs(h)))
    meas_s = abs(m["sigma"] - fine_m["sigma"]) / m["sigma"]
    r_h, r_s = est["harmonics_rel_max"] / meas_h, est["sigma_rel"] / meas_s
    return {"estimated_harmonics": est["harmonics_rel_max"], "measured_harmonics": meas_h,
            "estimated_sigma": est["sigma_rel"], "measured_sigma": meas_s, "order_used": est["order"],
            "estimate_ratio": {"harmonics": r_h, "sigma": r_s},
            "within_3x": bool(1 / 3 <= r_h <= 3 and 1 / 3 <= r_s <= 3)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="results/convergence")
    ap.add_argument("--stop-time", type=float, default=12.0)
    ap.add_argument("--start", type=float, default=6.0, help="evaluation from this time [s]")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sc0 = load_scenario(SCENARIO_DIR / "asm2_single.toml").with_run(stop_time=args.stop_time)
    span = float(sc0.instance("catenary").parameters.get("span_length", 65.0))
    sc0 = sc0.with_evaluation(start=args.start, span_length=span)
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir = Path(tmp)
        build_fmus(fmu_dir, log=None)
        fine = run_scenario(sc0.with_run(step=0.000125, algorithm="iterative", error_estimate=False),
                            build_dir=fmu_dir, progress=False)
        _, fine_h, ref_h, fine_sig, ref_sig = harmonics(fine, args.start)
        table = {}
        for algo in ALGORITHMS:
            rows = []
            for h in STEPS:
                res = run_scenario(sc0.with_run(step=h, algorithm=algo), build_dir=fmu_dir, progress=False)
                if res.outcome.status != "completed":
                    rows.append({"step_s": h, "status": res.outcome.status})
                    continue
                _, got, ref, sig, sig_ref = harmonics(res, args.start)
                e_cf, s_cf = errors(got, ref, sig, sig_ref)
                e_fine, s_fine = errors(got, fine_h, sig, fine_sig)
                check = estimate_check(res, fine, span) if "error_estimate" in res.summary["pantographs"][
                    res.scenario.pantographs[0].name] else {"estimate": res.summary["error_estimate"]["method"]}
                rows.append({"step_s": h, "harmonics_vs_closed_form": e_cf, "sigma_vs_closed_form": s_cf,
                             "harmonics_vs_fine": e_fine, "sigma_vs_fine": s_fine,
                             "iterations_per_step": res.summary["iterations_per_step"]["mean"],
                             "real_time_factor": res.summary["real_time_factor"], **check})
                print(f"{algo:>12} h = {h * 1e3:5.3f} ms: harmonics {e_cf:.2e} (closed form) "
                      f"{e_fine:.2e} (fine), sigma {s_cf:.2e}; estimate/measured "
                      f"{check.get('estimate_ratio')}", file=sys.stderr, flush=True)
            for a, b in zip(rows[:-1], rows[1:]):
                if "harmonics_vs_fine" in a and "harmonics_vs_fine" in b:
                    b["order_vs_fine"] = float(np.log2(a["harmonics_vs_fine"] / b["harmonics_vs_fine"]))
                    b["order_vs_closed_form"] = float(np.log2(a["harmonics_vs_closed_form"]
                                                              / b["harmonics_vs_closed_form"]))
            table[algo] = rows
    fine_err = errors(fine_h, ref_h, fine_sig, ref_sig)
    result = {"scenario": "asm2_single (300 km/h)", "stop_time_s": args.stop_time,
              "evaluation_from_s": args.start,
              "fine_reference": {"step_s": 0.000125, "algorithm": "iterative",
                                 "harmonics_vs_closed_form": fine_err[0], "sigma_vs_closed_form": fine_err[1]},
              "table": table,
              "estimates_within_3x": all(r.get("within_3x", False) for rows in table.values() for r in rows)}
    (out / "convergence.json").write_text(json.dumps(result, indent=2))
    lines = ["| algorithm | step [ms] | harmonics vs closed form | order | harmonics vs 0.125 ms | order | "
             "sigma vs closed form | estimated harmonics / sigma error (÷ measured) |",
             "|---|---|---|---|---|---|---|---|"]
    for algo, rows in table.items():
        for r in rows:
            if "harmonics_vs_fine" not in r:
                lines.append(f"| {algo} | {r['step_s'] * 1e3:g} | {r['status']} | | | | | |")
                continue
            o1 = f"{r['order_vs_closed_form']:.2f}" if "order_vs_closed_form" in r else ""
            o2 = f"{r['order_vs_fine']:.2f}" if "order_vs_fine" in r else ""
            est = (f"{r['estimated_harmonics']:.2e} ({r['estimate_ratio']['harmonics']:.2f}) / "
                   f"{r['estimated_sigma']:.2e} ({r['estimate_ratio']['sigma']:.2f})"
                   if "estimate_ratio" in r else r.get("estimate", ""))
            lines.append(f"| {algo} | {r['step_s'] * 1e3:g} | {r['harmonics_vs_closed_form']:.2e} | {o1} | "
                         f"{r['harmonics_vs_fine']:.2e} | {o2} | {r['sigma_vs_closed_form']:.2e} | {est} |")
    (out / "convergence.md").write_text("\n".join(lines) + "\n")
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.6), layout="constrained")
    for algo, rows in table.items():
        hs = [r["step_s"] * 1e3 for r in rows if "harmonics_vs_fine" in r]
        ax.loglog(hs, [r["harmonics_vs_fine"] for r in rows if "harmonics_vs_fine" in r], "o-", label=f"{algo} vs 0.125 ms")
        ax.loglog(hs, [r["harmonics_vs_closed_form"] for r in rows if "harmonics_vs_fine" in r], "x:",
                  color=ax.lines[-1].get_color(), label=f"{algo} vs closed form")
    h = np.array([0.25, 4.0])
    for p, c in ((1, 0.02), (3, 5e-5)):
        ax.loglog(h, c * h**p, color="grey", lw=0.6, ls="--")
        ax.text(h[-1], c * h[-1] ** p, f" order {p}", fontsize=7, color="grey")
    ax.axhline(0.01, color="k", lw=0.6)
    ax.set_xlabel("communication step [ms]")
    ax.set_ylabel("max relative error of the CF harmonics")
    ax.set_title("Coupling error, ASM2 + 3-mass pantograph, 300 km/h")
    ax.legend(fontsize=7)
    fig.savefig(out / "convergence.png", dpi=120)
    plt.close(fig)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
