"""Run a scenario end to end: FMUs (built or found) -> validation -> execution with an
algorithm and observers -> EN 50317 statistics -> files (results, summary, plot).

``run_scenario`` is what ``pcosim run SCENARIO --out DIR`` calls; it is as usable from Python.
"""
from __future__ import annotations

import json
import sys
import time
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pcosim_base import InputError

from .accuracy import NOMINAL_ORDER, estimate, force_measures
from .algorithms import Adaptive, Iterative, make_algorithm
from .build import resolve_fmus
from .cache import offer_fit_store
from .companions import COMPANION_FACTORS, MODES, Companions
from .evaluation.closed_form import closed_form_figure, closed_form_summary, may_apply
from .execution import Execution, FmuCallTimeout, Interrupts, RunOutcome, Watchdog, blas_threads, simulate
from .figure_jobs import FigureJobs
from .fmi import FmuError, model_info, unit_definitions
from .observers import Bound, Guard, ProgressBar, Recorder
from .output import OutputFolder, write_csv
from .plots import contact_force_figure
from .scenario import Scenario, ScenarioError
from .ssp import load_system
from .stats import en50317_statistics, filter_description, window_max, window_sensitivity
from .ticks import to_ticks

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
    late_signal: int | None = None  # a signal that arrived while the files were written


def run_scenario(scenario: Scenario | str | Path, out_dir: str | Path | None = None,
                 build_dir: str | Path | None = None, progress: bool | None = None,
                 algorithm: str | None = None, write_plots: bool = True,
                 started: float | None = None) -> RunResult:
    """Run a scenario (object, TOML path or SSP archive); write results to ``out_dir`` if given.

    The summary's ``timing`` says where the time went: set-up, stepping, the error
    estimate's companion runs, evaluation, writing, and the whole run, counted from
    ``started`` (a ``time.perf_counter()`` value: when the command began, before this call)
    or from this call.

    Everything is checked before the output folder is touched. A failure of an FMU mid-run,
    a diverging run, an FMU call that does not return, or Ctrl-C ends the run with what was
    recorded kept and written; ``result.outcome.status`` says which. The files are written
    whole or not at all (:class:`~.output.OutputFolder`), and a signal arriving while they
    are written waits until they are (``result.late_signal``).
    """
    t_setup = time.perf_counter()
    started = t_setup if started is None else started
    offer_fit_store()  # before any FMU is instantiated or companion started
    sc = scenario if isinstance(scenario, Scenario) else load_system(scenario)
    if algorithm:
        sc = sc.with_run(algorithm=algorithm)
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
    recorded = _recorded(sc)
    _check_record_size(sc, n_steps, len(recorded))
    run = _Run(sc, paths, couplings, algo, sc.warnings(paths), t_setup, write_plots, started)
    companions = None
    try:
        companions, no_estimate = _start_companions(sc, paths, build_dir)
        run.figures = FigureJobs(_figure_names(sc, paths) if out_dir is not None and write_plots else [])
        with (OutputFolder(out_dir) if out_dir is not None else nullcontext()) as folder, \
                Interrupts() as interrupts, blas_threads():
            # from here on, Ctrl-C (SIGTERM, SIGHUP) ends the run between FMU calls
            run.stop_companions = companions.cancel if companions is not None else None
            outcome, rec = _main_run(sc, paths, couplings, algo, recorded, n_steps, step_ticks, run, folder,
                                     interrupts, progress)
            if no_estimate and outcome.status == "completed":
                run.companions = {COMPANION_FACTORS[0]: no_estimate}
            if companions is not None and outcome.status == "completed":
                t0 = time.perf_counter()
                run.companions, run.companions_mode = companions.collect(interrupts), companions.mode
                run.companions_time = time.perf_counter() - t0
            result = run.finish(outcome, rec, folder)
            result.late_signal = interrupts.signal if interrupts.requested and outcome.status != "interrupted" else None
    finally:
        if companions is not None:
            companions.cancel()
        if run.figures is not None:
            run.figures.close()
    return result


#: The run's figures: the contact force, the record against the closed form
FORCE_FIGURE, CLOSED_FORM_FIGURE = "contact_force.png", "closed_form.png"


def _figure_names(sc: Scenario, paths: dict) -> list[str]:
    """The figures a run of ``sc`` may draw."""
    return ([FORCE_FIGURE] if sc.pantographs else []) + ([CLOSED_FORM_FIGURE] if may_apply(sc, paths) else [])


def _start_companions(sc: Scenario, paths: dict, build_dir) -> tuple[Companions | None, str]:
    """The error estimate's companion runs, started, or why the estimate has none ("" when
    it is not asked for)."""
    if not sc.run.error_estimate:
        return None, ""
    ev = sc.evaluation
    window = min(ev.end if ev.end is not None else sc.run.stop_time, sc.run.stop_time) - ev.start
    if sc.run.algorithm == "adaptive":
        return None, "an adaptive run keeps its own local error under [run] error_tolerance (see 'adaptive')"
    if window < 8 * COMPANION_FACTORS[-1] * sc.run.step * sc.run.record_every:
        return None, "the evaluation window is too short for the companion runs"
    return Companions(sc, paths, build_dir, _companion), ""


def _main_run(sc, paths, couplings, algo, recorded, n_steps, step_ticks, run, folder, interrupts, progress):
    """The FMUs instantiated, initialised and stepped: (outcome, recorder)."""
    exe = Execution(sc, paths, observed=recorded, couplings=couplings)
    rec = None
    try:
        with Watchdog(sc.run.call_timeout, exe=exe, on_stuck=lambda msg: run.finish_stuck(_stuck(msg, exe), rec, folder)) \
                as watchdog:
            watchdog.arm("in the set-up", sc.run.setup_timeout, "setup_timeout")
            try:
                exe.initialize(algo)
            except FmuError:
                if watchdog.fired:
                    raise ScenarioError(watchdog.fired) from None
                raise
            except FmuCallTimeout as exc:
                raise ScenarioError(str(exc)) from None
            watchdog.disarm()
            run.warnings += [f"instance '{n}': {w}" for n, i in exe.instances.items() for w in i.warnings()]
            if interrupts.requested:
                raise KeyboardInterrupt("during the set-up of the FMUs, before the first step: nothing was run")
            rec = Recorder(exe, recorded, n_steps, sc.run.record_every)
            run.setup_time = time.perf_counter() - run.t_setup
            show = sys.stderr.isatty() if progress is None else progress
            observers = [rec, Guard(exe, _bounds(sc, paths))]
            observers += [ProgressBar(n_steps, step_ticks)] if show and n_steps > 2000 else []
            outcome = simulate(exe, algo, observers, n_steps, interrupts, watchdog)
    finally:
        exe.close()
    return outcome, rec


def _companion(sc: Scenario, build_dir: str | None):
    """One companion run (in its own process): (status, message, signal, the record of the
    pantographs' forces and positions as an object with ``time`` and ``data``)."""
    from types import SimpleNamespace
    try:
        res = run_scenario(sc, build_dir=build_dir, progress=False, write_plots=False)
    except InputError as exc:
        return "could not be made", str(exc), None, None
    refs = [r for role in sc.pantographs for r in (role.force, role.position) if r]
    record = SimpleNamespace(time=res.time, data={r: res.data[r] for r in refs if r in res.data})
    return res.outcome.status, res.outcome.message, res.outcome.signal, record


def _stuck(message: str, exe: Execution) -> RunOutcome:
    """The outcome of a run whose FMU calls could not be interrupted."""
    return RunOutcome(status="failed", message=message, failed_time=exe.time, steps=exe.tick // exe.step_ticks,
                      failed_instance=next((n for n, i in exe.instances.items() if i.in_call), ""))


def _recorded(sc: Scenario) -> list[str]:
    """Every variable a run records: the pantographs' roles, the connections' sources, the
    scenario's ``record``."""
    out = [r for role in sc.pantographs for r in (role.force, role.position, role.height, role.uplift) if r]
    out += [c.source for c in sc.connections] + list(sc.record)
    return list(dict.fromkeys(out))


def _bounds(sc: Scenario, paths: dict) -> list[Bound]:
    """The limits of the pantographs' contact forces and wire heights, in each output's unit."""
    out = []
    for role in sc.pantographs:
        for ref, limit, si_unit, setting in ((role.force, sc.run.force_limit, "N", "force_limit"),
                                             (role.height, sc.run.height_limit, "m", "height_limit"),
                                             (role.uplift, sc.run.height_limit, "m", "height_limit")):
            if not ref:
                continue
            inst, var = ref.split(".", 1)
            unit = model_info(paths[inst])[2][var].unit
            ud = unit_definitions(paths[inst]).get(unit)
            factor = ud.factor if ud is not None else 1.0
            out.append(Bound(ref, limit / factor, unit or si_unit, setting, limit, si_unit))
    return out


@dataclass
class _Run:
    """What a run's results are made of, besides the outcome and the record."""

    sc: Scenario
    paths: dict
    couplings: list
    algo: object
    warnings: list
    t_setup: float
    write_plots: bool
    started: float  # when the command began (time.perf_counter)
    setup_time: float = 0.0
    companions_time: float = 0.0
    simulated: float = 0.0  # the simulated time [s]
    companions: dict | None = None  # the error estimate's companion runs (_companions)
    companions_mode: str = ""  # how they were made (a key of companions.MODES)
    figures: FigureJobs | None = None  # who draws the figures
    stop_companions: object = None  # stops the companion runs under way

    def finish_stuck(self, outcome: RunOutcome, rec: Recorder | None, folder: OutputFolder | None) -> RunResult:
        """:meth:`finish` for a run whose process is about to end (an FMU call that could
        not be interrupted): the companion runs stopped first."""
        if self.stop_companions is not None:
            self.stop_companions(at_once=True)
        return self.finish(outcome, rec, folder)

    def finish(self, outcome: RunOutcome, rec: Recorder | None, folder: OutputFolder | None) -> RunResult:
        """The statistics and the summary; the files written when there is a ``folder``."""
        t_eval = time.perf_counter()
        sc = self.sc
        t = rec.times if rec is not None else np.zeros(0)
        self.simulated = float(t[-1] - t[0]) if t.size else 0.0
        data = {ref: rec.column(ref) for ref in rec.variables} if rec is not None else {}
        figures = self.figures or FigureJobs([])
        force_figure = folder is not None and _has_force_figure(sc, t, self.write_plots)
        if force_figure:  # handed over first: it is drawn while the run is evaluated
            folder.add(FORCE_FIGURE, lambda path: figures.draw(FORCE_FIGURE, contact_force_figure, path, sc, t, data))
        try:
            stats, summary, t_evaluated = self._evaluate(outcome, t, data if rec is not None else None, t_eval)
            if folder is not None:
                _write(folder, summary, sc, t, data, self.write_plots, figures,
                       lambda t_written: self._timing(outcome, t_eval, t_evaluated, t_written))
        except BaseException:
            if force_figure:  # its helper's file is written before the folder discards what it holds
                try:
                    figures.wait()
                except Exception:  # noqa: BLE001 - the first failure is the one to report
                    pass
            raise
        return RunResult(sc, outcome, t, data, stats, summary, folder.path if folder is not None else None)

    def _evaluate(self, outcome: RunOutcome, t: np.ndarray, data: dict | None, t_eval: float) -> tuple:
        """(statistics, summary, the time the evaluation ended): EN 50317 statistics of each
        pantograph (none without a record, ``data`` None), the error estimate, the
        closed-form check and the timing so far."""
        sc, ev = self.sc, self.sc.evaluation
        stats = {}
        for role in sc.pantographs if data is not None else ():
            stats[role.name] = en50317_statistics(t, data[role.force], ev.start, ev.end, ev.lowpass_hz,
                                                  ev.filter, ev.filter_order)
            if role.uplift:
                stats[role.name]["uplift_max_m"] = window_max(t, data[role.uplift], ev.start, ev.end)
            if ev.span_length and role.position:
                stats[role.name]["window_check"] = window_sensitivity(t, data[role.force], data[role.position],
                                                                      ev.start, ev.end, ev.span_length,
                                                                      ev.lowpass_hz, ev.filter, ev.filter_order)
            mean = stats[role.name].get("mean")
            if mean is not None and mean < 0:
                self.warnings.append(f"pantograph '{role.name}': its force '{role.force}' has a negative mean "
                                     f"({mean:.1f} N) in the evaluation window; a contact force pushes the head "
                                     "down and is > 0 in contact: is the output's sign the other way?")
        data = data if data is not None else {}
        estimate = self._error_estimate(t, data, stats) if self.companions is not None else None
        summary = self._summary(outcome, t, stats)
        if estimate is not None:
            summary["error_estimate"] = estimate
        try:
            summary["closed_form"] = closed_form_summary(sc, self.paths, t, data, self.couplings)
        except Exception as exc:  # a comparison that fails must not cost the run its files
            summary["closed_form"] = {"applies": False, "reason": f"the comparison failed ({type(exc).__name__}: "
                                                                  f"{exc}); the run's own results are unaffected"}
        t_evaluated = time.perf_counter()
        summary["timing"] = self._timing(outcome, t_eval, t_evaluated, None)
        return stats, summary, t_evaluated

    def _timing(self, outcome: RunOutcome, t_eval: float, t_evaluated: float, t_written: float | None) -> dict:
        """Where the run's time went [s]: ``before`` (from the command's start to this run:
        starting Python, imports, loading the scenario, exporting native FMUs), ``setup``
        (FMUs found or built, instantiated, initialised), ``stepping``, ``error_estimate``
        (its companion runs), ``evaluation`` (statistics, estimate, closed-form check),
        ``writing`` (the files before the summary), ``whole_run`` (from the command's start
        to the summary) and the real-time factors of the stepping and of the whole run."""
        end = t_written if t_written is not None else t_evaluated
        whole = end - self.started
        out = {"before_s": self.t_setup - self.started, "setup_s": self.setup_time, "stepping_s": outcome.wall_time,
               "error_estimate_s": self.companions_time, "evaluation_s": t_evaluated - t_eval,
               "writing_s": (t_written - t_evaluated) if t_written is not None else 0.0, "whole_run_s": whole}
        out["companion_runs"] = self.companions_mode or None
        sim = self.simulated
        out["real_time_stepping"] = sim / outcome.wall_time if outcome.wall_time > 0 and sim else None
        out["real_time_whole_run"] = sim / whole if whole > 0 and sim else None
        return out

    def _error_estimate(self, t, data: dict, stats: dict) -> dict:
        """Each pantograph's estimated errors (into ``stats``) from the companion runs, and
        how they were made."""
        sc, ev = self.sc, self.sc.evaluation
        made = {k: r for k, r in self.companions.items() if not isinstance(r, str)}
        why = next((r for r in self.companions.values() if isinstance(r, str)), "")
        info = {"method": "Richardson extrapolation from companion runs at 2 and 4 times the step",
                "steps_s": [sc.run.step] + [k * sc.run.step for k in made], "missing": why or None,
                "companion_runs": MODES.get(self.companions_mode), "companion_mode": self.companions_mode or None}
        if COMPANION_FACTORS[0] not in made:
            info["method"] = "none: " + why
            return info

        every = max(made) * sc.run.record_every  # the samples all three runs share: the coarsest's

        def measures(tt, dd, role, k):
            s = slice(None, None, every // (k * sc.run.record_every))
            x = dd[role.position][s] if role.position else None
            return force_measures(tt[s], dd[role.force][s], x, ev.start, ev.end, ev.lowpass_hz, ev.span_length,
                                  ev.filter, ev.filter_order)

        nominal = NOMINAL_ORDER.get(self.algo.name, 1.0)
        for role in sc.pantographs:
            main = measures(t, data, role, 1)
            k2, k4 = COMPANION_FACTORS
            coarse = measures(made[k2].time, made[k2].data, role, k2)
            coarser = measures(made[k4].time, made[k4].data, role, k4) if k4 in made else None
            if main is None or coarse is None:
                info["missing"] = "the evaluation window holds too few samples of the companion runs"
                continue
            stats[role.name]["error_estimate"] = estimate(main, coarse, coarser, nominal)
        return info

    def _summary(self, outcome: RunOutcome, t: np.ndarray, stats: dict) -> dict:
        sc, algo, ev = self.sc, self.algo, self.sc.evaluation
        iterative = isinstance(algo, Iterative)
        n_done = sum(outcome.sweeps.values())
        summary = {
            "title": sc.title,
            "status": outcome.status,
            "message": outcome.message,
            "warnings": self.warnings,
            "settings": {"algorithm": algo.name, "coupling": algo.describe(), "step_s": sc.run.step,
                         "stop_time_s": sc.run.stop_time,
                         "tolerance": sc.run.tolerance if iterative else None,
                         "max_iterations": sc.run.max_iterations if iterative else None,
                         "relaxation": sc.run.relaxation if iterative else None,
                         "acceleration": algo._mode if iterative else None,
                         "evaluation_window_s": [ev.start, ev.end if ev.end is not None else sc.run.stop_time],
                         "lowpass_hz": ev.lowpass_hz,
                         "filter": filter_description(ev.lowpass_hz, ev.filter, ev.filter_order),
                         "limits": {"force_N": sc.run.force_limit, "height_m": sc.run.height_limit,
                                    "call_timeout_s": sc.run.call_timeout,
                                    "setup_timeout_s": sc.run.setup_timeout}},
            "instances": {i.name: {"fmu": str(self.paths[i.name]), "parameters": i.parameters}
                          for i in sc.instances},
            "units": [k.note for k in self.couplings if k.note],
            "fmu_notes": _fmu_notes(sc, self.paths),
            "transformations": {k.target: {"source": k.source, "factor": k.factor, "offset": k.offset}
                                for k in self.couplings if (k.factor, k.offset) != (1.0, 0.0)},
            "pantographs": stats,
            "steps": outcome.steps,
            "simulated_time_s": float(t[-1]) if t.size else 0.0,
            "adaptive": ({"accepted_steps": algo.accepted, "rejected_steps": algo.rejected,
                          "fmu_steps": algo.accepted + algo.rejected, "smallest_step_s": algo.smallest,
                          "largest_step_s": algo.largest, "largest_defect": algo.largest_error,
                          "error_tolerance": sc.run.error_tolerance}
                         if isinstance(algo, Adaptive) else None),
            "iterations_per_step": {"mean": (sum(k * n for k, n in outcome.sweeps.items()) / n_done) if n_done else 0.0,
                                    "max": max(outcome.sweeps, default=0),
                                    "unconverged_steps": getattr(algo, "unconverged_steps", 0)},
            "wall_time_s": outcome.wall_time,
            "setup_time_s": self.setup_time,
            "real_time_factor": (float(t[-1]) / outcome.wall_time) if outcome.wall_time > 0 and t.size else None,
        }
        if outcome.status == "failed":
            summary["failure"] = {"instance": outcome.failed_instance, "time_s": outcome.failed_time}
        return summary


def _has_force_figure(sc: Scenario, t: np.ndarray, write_plots: bool) -> bool:
    return bool(write_plots and t.size > 8 and sc.pantographs)


def _write(folder: OutputFolder, summary: dict, sc: Scenario, t: np.ndarray, data: dict, write_plots: bool,
           figures: FigureJobs, timing=None) -> None:
    """The run's files, each whole: the figures handed to ``figures`` first (drawn beside
    the rest where it has helpers; the force figure was handed over before the evaluation),
    the records (NumPy and CSV), the summary last, its ``timing`` made by ``timing(now)`` just
    before it is written."""
    def npz(path):
        with open(path, "wb") as f:
            np.savez_compressed(f, time=t, **data)

    def csv(path):
        write_csv(path, ["time"] + list(data), [t] + [data[c] for c in data])

    files = ["results.npz", "results.csv", "summary.json"]
    if _has_force_figure(sc, t, write_plots):
        files.insert(2, FORCE_FIGURE)
    if write_plots and summary.get("closed_form", {}).get("applies"):
        folder.add(CLOSED_FORM_FIGURE, lambda path: figures.draw(CLOSED_FORM_FIGURE, closed_form_figure, path,
                                                                 summary["closed_form"]))
        files.insert(-1, CLOSED_FORM_FIGURE)
    folder.add("results.npz", npz)
    folder.add("results.csv", csv)
    folder.settle(figures.wait)
    summary["files"] = files
    if timing is not None:
        summary["timing"] = timing(time.perf_counter())
    folder.add("summary.json", lambda path: path.write_text(json.dumps(summary, indent=2, default=float)))
    folder.commit()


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


def _check_record_size(sc: Scenario, n_steps: int, n_vars: int) -> None:
    """Refuse a run whose record would not fit: (samples x recorded variables) doubles."""
    samples = n_steps // sc.run.record_every + 1
    size = 8 * samples * (n_vars + 1)  # and the time
    if size > MAX_RECORD_BYTES:
        every = -(-8 * (n_steps + 1) * (n_vars + 1) // MAX_RECORD_BYTES)
        raise ScenarioError(f"[run] the record of {samples} samples of {n_vars} variables and the time would take "
                            f"{size / 2**30:.1f} GiB (limit {MAX_RECORD_BYTES / 2**30:g} GiB): set record_every "
                            f">= {every} or a shorter stop_time")

