"""Run a scenario end to end: FMUs (built or found) -> validation -> execution with an
algorithm and observers -> EN 50317 statistics -> files (results, summary, plot).

``run_scenario`` is what ``pcosim run SCENARIO --out DIR`` calls; it is as usable from Python.
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .algorithms import Iterative, make_algorithm
from .build import resolve_fmus
from .execution import Execution, Interrupts, RunOutcome, simulate, to_ticks
from .fmi import model_info
from .observers import ProgressBar, Recorder
from .plots import contact_force_figure
from .scenario import Scenario, ScenarioError
from .ssp import load_system
from .stats import en50317_statistics, window_max, window_sensitivity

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


def run_scenario(scenario: Scenario | str | Path, out_dir: str | Path | None = None,
                 build_dir: str | Path | None = None, progress: bool | None = None,
                 algorithm: str | None = None, write_plots: bool = True) -> RunResult:
    """Run a scenario (object, TOML path or SSP archive); write results to ``out_dir`` if given.

    A failure of an FMU mid-run, or Ctrl-C, ends the run with what was recorded kept and
    written; ``result.outcome.status`` says which.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_system(scenario)
    if algorithm:
        sc = sc.with_run(algorithm=algorithm)
    t_setup = time.perf_counter()
    paths = sc.validate(resolve_fmus(sc, Path(build_dir) if build_dir else None))
    couplings = sc.couplings(paths)
    algo = make_algorithm(sc.run, [i.name for i in sc.instances])
    algo.check({i.name: model_info(paths[i.name])[0] for i in sc.instances})
    step_ticks = to_ticks(sc.run.step, "[run] step")
    stop_ticks = to_ticks(sc.run.stop_time, "[run] stop_time")
    if stop_ticks % step_ticks:
        raise ScenarioError(f"[run] stop_time ({sc.run.stop_time:g} s) must be a whole number of "
                            f"steps ({sc.run.step:g} s)")
    n_steps = stop_ticks // step_ticks
    _check_record_size(sc, n_steps)
    recorded = []
    for role in sc.pantographs:
        recorded += [r for r in (role.force, role.position, role.height, role.uplift) if r]
    recorded += [c.source for c in sc.connections]
    recorded += list(sc.record)
    with Interrupts() as interrupts:  # Ctrl-C from here on ends the run between FMU calls
        exe = Execution(sc, paths, observed=recorded, couplings=couplings)
        try:
            exe.initialize(algo)
            if interrupts.requested:
                raise KeyboardInterrupt("during the set-up of the FMUs, before the first step: nothing was run")
            rec = Recorder(exe, recorded, n_steps, sc.run.record_every)
            setup_time = time.perf_counter() - t_setup
            show = sys.stderr.isatty() if progress is None else progress
            observers = [rec] + ([ProgressBar(n_steps)] if show and n_steps > 2000 else [])
            outcome = simulate(exe, algo, observers, n_steps, interrupts)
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
    n_done = sum(outcome.sweeps.values())
    summary = {
        "title": sc.title,
        "status": outcome.status,
        "message": outcome.message,
        "settings": {"algorithm": algo.name, "coupling": algo.describe(), "step_s": sc.run.step,
                     "stop_time_s": sc.run.stop_time,
                     "tolerance": sc.run.tolerance if isinstance(algo, Iterative) else None,
                     "max_iterations": sc.run.max_iterations if isinstance(algo, Iterative) else None,
                     "relaxation": sc.run.relaxation if isinstance(algo, Iterative) else None,
                     "evaluation_window_s": [ev.start, ev.end if ev.end is not None else sc.run.stop_time],
                     "lowpass_hz": ev.lowpass_hz},
        "instances": {i.name: {"fmu": str(paths[i.name]), "parameters": i.parameters} for i in sc.instances},
        "units": [k.note for k in couplings if k.note],
        "fmu_notes": _fmu_notes(sc, paths),
        "transformations": {k.target: {"source": k.source, "factor": k.factor, "offset": k.offset}
                            for k in couplings if (k.factor, k.offset) != (1.0, 0.0)},
        "pantographs": stats,
        "steps": outcome.steps,
        "simulated_time_s": float(t[-1]) if t.size else 0.0,
        "iterations_per_step": {"mean": (sum(k * n for k, n in outcome.sweeps.items()) / n_done) if n_done else 0.0,
                                "max": max(outcome.sweeps, default=0),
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
            contact_force_figure(out / "contact_force.png", sc, t, data)
            summary["files"].append("contact_force.png")
        (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    return RunResult(sc, outcome, t, data, stats, summary, out)


def _fmu_notes(sc: Scenario, paths: dict) -> list[str]:
    """What the FMUs' model descriptions say that a reader of the results should know."""
    notes = []
    for inst in sc.instances:
        cs = model_info(paths[inst.name])[0].coSimulation
        if cs.needsExecutionTool:
            notes.append(f"instance '{inst.name}': its FMU declares it needs an execution tool "
                         "(needsExecutionTool = true); it was instantiated with what this machine has")
        if not cs.canGetAndSetFMUstate:
            notes.append(f"instance '{inst.name}': its FMU cannot save and restore its state "
                         "(canGetAndSetFMUstate = false)")
    return notes


#: The most memory the record of a run may take [bytes].
MAX_RECORD_BYTES = 4 * 2**30


def _check_record_size(sc: Scenario, n_steps: int) -> None:
    """Refuse a run whose record would not fit: (samples x recorded variables) doubles."""
    n_vars = len({r for role in sc.pantographs for r in (role.force, role.position, role.height, role.uplift) if r}
                 | {c.source for c in sc.connections} | set(sc.record))
    samples = n_steps // sc.run.record_every + 1
    size = 8 * samples * (n_vars + 1)  # and the time
    if size > MAX_RECORD_BYTES:
        every = -(-8 * (n_steps + 1) * (n_vars + 1) // MAX_RECORD_BYTES)
        raise ScenarioError(f"[run] the record of {samples} samples of {n_vars} variables and the time would take "
                            f"{size / 2**30:.1f} GiB (limit {MAX_RECORD_BYTES / 2**30:g} GiB): set record_every "
                            f">= {every} or a shorter stop_time")

