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
from .stats import en50317_statistics, lowpass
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
        recorded += [r for r in (role.force, role.position, role.height) if r]
    recorded += [c.source for c in sc.connections]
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
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ev = sc.evaluation
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), layout="constrained", sharex=True)
    for role in sc.pantographs:
        x = data[role.position]
        F = data[role.force]
        axes[0].plot(x, F, lw=0.5, alpha=0.5, label=f"{role.name}: raw")
        axes[0].plot(x, lowpass(t, F, ev.lowpass_hz), lw=1.0, label=f"{role.name}: < {ev.lowpass_hz:g} Hz")
        if role.height:
            axes[1].plot(x, 1e3 * data[role.height], lw=0.8, label=role.name)
    for ax in axes:
        i0 = np.searchsorted(t, ev.start)
        for role in sc.pantographs[:1]:
            xw = data[role.position]
            if 0 <= i0 < xw.size:
                ax.axvline(xw[i0], color="k", ls=":", lw=0.8)
    axes[0].set_ylabel("contact force [N]")
    axes[0].set_title(sc.title or "co-simulation")
    axes[0].legend(fontsize=7, ncol=2)
    axes[1].set_ylabel("wire height at the contact [mm]")
    axes[1].set_xlabel("position x [m]  (dotted: start of the evaluation window)")
    axes[1].legend(fontsize=7)
    fig.savefig(out / "contact_force.png", dpi=110)
    plt.close(fig)
    return ["contact_force.png"]
