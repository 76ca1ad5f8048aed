"""Run a scenario end to end: validate, initialise, step, record, summarise, plot.

``run_scenario`` is what ``pcosim run SCENARIO --out DIR`` calls; it is as usable from Python.
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .execution import Execution, Recorder, RunOutcome, make_algorithm, simulate, to_ticks
from .stats import en50317_statistics, lowpass, window_max, window_sensitivity
from .system import Scenario, ScenarioError, load_scenario

__all__ = ["RunResult", "run_scenario"]


@dataclass
class RunResult:
    scenario: Scenario
    outcome: RunOutcome
    time: np.ndarray
    data: dict  # 'instance.variable' -> array
    statistics: dict  # pantograph name -> EN 50317 figures
    summary: dict
    out_dir: Path | None


def _progress_bar(total: int, enabled: bool):
    if not enabled:
        return None, lambda: None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover
        return None, lambda: None
    bar = tqdm(total=total, unit="step", file=sys.stderr, mininterval=0.5, leave=False)
    last = [0]

    def update(k):
        bar.update(k - last[0])
        last[0] = k

    return update, bar.close


def run_scenario(scenario: Scenario | str | Path, out_dir: str | Path | None = None,
                 build_dir: str | Path | None = None, progress: bool | None = None,
                 algorithm: str | None = None, write_plots: bool = True) -> RunResult:
    """Run a scenario (object or TOML path); write results to ``out_dir`` if given.

    A failure of an FMU mid-run, or Ctrl-C, ends the run with what was recorded kept and
    written; ``result.outcome.status`` says which.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if algorithm:
        sc = sc.with_run(algorithm=algorithm)
    t_setup = time.perf_counter()
    paths = sc.validate(Path(build_dir) if build_dir else None)
    step_ticks = to_ticks(sc.run.step, "[run] step")
    stop_ticks = to_ticks(sc.run.stop_time, "[run] stop_time")
    if stop_ticks % step_ticks:
        raise ScenarioError(f"[run] stop_time ({sc.run.stop_time:g} s) must be a whole number of "
                            f"steps ({sc.run.step:g} s)")
    n_steps = stop_ticks // step_ticks
    recorded = []
    for role in sc.pantographs:
        recorded += [r for r in (role.force, role.position, role.height, role.uplift) if r]
    recorded += [c.source for c in sc.connections]
    recorded += list(sc.record)
    exe = Execution(sc, paths, algorithm, observed=recorded)
    try:
        exe.initialize()
        rec = Recorder(exe, recorded, n_steps, sc.run.record_every)
        algo = make_algorithm(sc, exe.names, algorithm)
        setup_time = time.perf_counter() - t_setup
        show = sys.stderr.isatty() if progress is None else progress
        update, close = _progress_bar(n_steps, show and n_steps > 2000)
        try:
            outcome = simulate(exe, algo, rec, n_steps, update)
        finally:
            close()
    finally:
        exe.close()
    t = rec.times
    data = {ref: rec.column(ref) for ref in rec.variables}
    ev = sc.evaluation
    stats = {}
    for role in sc.pantographs:
        stats[role.name] = en50317_statistics(t, data[role.force], ev.start, ev.end, ev.lowpass_hz)
        if role.uplift:
            stats[role.name]["uplift_max_m"] = window_max(t, data[role.uplift], ev.start, ev.end)
        if ev.span_length and role.position:
            stats[role.name]["window_check"] = window_sensitivity(t, data[role.force], data[role.position],
                                                                  ev.start, ev.end, ev.span_length,
                                                                  ev.lowpass_hz)
    it = np.asarray(outcome.iterations)
    summary = {
        "title": sc.title,
        "status": outcome.status,
        "message": outcome.message,
        "settings": {"algorithm": algo.name, "step_s": sc.run.step, "stop_time_s": sc.run.stop_time,
                     "tolerance": sc.run.tolerance if algo.name == "iterative" else None,
                     "max_iterations": sc.run.max_iterations if algo.name == "iterative" else None,
                     "relaxation": sc.run.relaxation if algo.name == "iterative" else None,
                     "evaluation_window_s": [ev.start, ev.end if ev.end is not None else sc.run.stop_time],
                     "lowpass_hz": ev.lowpass_hz},
        "instances": {i.name: {"fmu": str(paths[i.name]), "parameters": i.parameters} for i in sc.instances},
        "pantographs": stats,
        "steps": outcome.steps,
        "simulated_time_s": float(t[-1]) if t.size else 0.0,
        "iterations_per_step": {"mean": float(it.mean()) if it.size else 0.0,
                                "max": int(it.max()) if it.size else 0,
                                "unconverged_steps": getattr(algo, "unconverged_steps", 0)},
        "wall_time_s": outcome.wall_time,
        "setup_time_s": setup_time,
        "real_time_factor": (float(t[-1]) / outcome.wall_time) if outcome.wall_time > 0 and t.size else None,
    }
    if outcome.status == "failed":
        summary["failure"] = {"instance": outcome.failed_instance, "time_s": outcome.failed_time}
    out = None
    if out_dir is not None:
        out = Path(out_dir)
        if out.exists() and not out.is_dir():
            raise ScenarioError(f"--out '{out}' exists and is not a folder")
        out.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(out / "results.npz", time=t, **data)
        cols = ["time"] + list(data)
        np.savetxt(out / "results.csv", np.column_stack([t] + [data[c] for c in data]), delimiter=",",
                   header=",".join(cols), comments="", fmt="%.10g")
        summary["files"] = ["results.npz", "results.csv", "summary.json"]
        if write_plots and t.size > 8 and sc.pantographs:
            summary["files"] += _plots(out, sc, t, data)
        (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    return RunResult(sc, outcome, t, data, stats, summary, out)


def _plots(out: Path, sc: Scenario, t, data) -> list[str]:
    """contact_force.png: the whole run (low-passed force), then the last 130 m the trailing
    (or only) pantograph ran, in detail (raw and low-passed force; wire height at the
    contact), against position."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ev = sc.evaluation
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), layout="constrained")
    last = sc.pantographs[-1].position
    x_end = float(data[last][-1])
    for role in sc.pantographs:
        x, F = data[role.position], data[role.force]
        Ff = lowpass(t, F, ev.lowpass_hz)
        axes[0].plot(x, Ff, lw=0.6, label=role.name)
        near = (x >= x_end - 130.0) & (x <= x_end)  # the same stretch of line for every pantograph
        axes[1].plot(x[near], F[near], lw=0.5, alpha=0.5, label=f"{role.name}: raw")
        axes[1].plot(x[near], Ff[near], lw=1.0, label=f"{role.name}: < {ev.lowpass_hz:g} Hz")
        if role.height:
            axes[2].plot(x[near], 1e3 * data[role.height][near], lw=0.8, label=role.name)
    i0 = int(np.searchsorted(t, ev.start))
    if i0 < t.size:
        axes[0].axvline(float(data[last][i0]), color="k", ls=":", lw=0.8)
    axes[0].set_title((sc.title or "co-simulation") + f" - contact force < {ev.lowpass_hz:g} Hz "
                      "(dotted: start of the evaluation window)", fontsize=9)
    axes[0].set_ylabel("contact force [N]")
    axes[1].set_ylabel("contact force [N]")
    axes[1].set_title("the last 130 m of line passed by every pantograph", fontsize=9)
    axes[2].set_ylabel("wire height at the contact [mm]")
    axes[2].set_xlabel("position x [m]")
    for ax in axes:
        ax.legend(fontsize=7, ncol=2)
    fig.savefig(out / "contact_force.png", dpi=110)
    plt.close(fig)
    return ["contact_force.png"]
