"""The :class:`Scenario`: a scenario's elements together, the checks of its run settings and
evaluation window, and its checks against the FMUs' model descriptions (names exist,
causality and units match) before anything runs, with what every connection carries.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from pathlib import Path

from .algorithms import ACCELERATIONS, ALGORITHMS
from .fmi import model_info, unit_definitions
from .scenario_elements import (FILTER_ORDERS, Connection, Coupling, Evaluation, Instance, PantographRole,
                                RunSettings, ScenarioError, split_ref)
from .stats import FILTERS
from .units import unit_conversion

__all__ = ["Scenario", "MAX_STOP_TIME", "check_run", "check_evaluation"]


@dataclass(frozen=True)
class Scenario:
    title: str
    instances: tuple[Instance, ...]
    connections: tuple[Connection, ...]
    run: RunSettings
    evaluation: Evaluation
    pantographs: tuple[PantographRole, ...]
    base_dir: Path = Path(".")
    record: tuple[str, ...] = ()  # further outputs to record ('instance.variable')
    notes: tuple[str, ...] = ()  # what the scenario's reader says of it (shown with the warnings)

    def instance(self, name: str) -> Instance:
        for inst in self.instances:
            if inst.name == name:
                return inst
        raise ScenarioError(f"no instance '{name}'; instances are {[i.name for i in self.instances]}")

    def with_parameters(self, overrides: dict[str, object]) -> "Scenario":
        """A copy with 'instance.parameter' values replaced (e.g. from ``--set``)."""
        names = {i.name for i in self.instances}
        changed: dict[str, dict] = {}
        for key, value in overrides.items():
            inst, var = split_ref(key)
            if inst not in names:
                raise ScenarioError(f"--set {key}: no instance '{inst}'; instances are {sorted(names)}")
            changed.setdefault(inst, {})[var] = value
        return replace(self, instances=tuple(Instance(i.name, i.fmu, {**i.parameters, **changed[i.name]})
                                             if i.name in changed else i for i in self.instances))

    def to_dict(self) -> dict:
        """The scenario as the data :func:`parse_scenario` reads (JSON- and TOML-able)."""
        run = {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.run.__dict__.items()}
        return {"title": self.title, "run": run,
                "evaluation": {k: v for k, v in self.evaluation.__dict__.items() if v is not None},
                "instances": [{"name": i.name, "fmu": i.fmu, "parameters": dict(i.parameters)} for i in self.instances],
                "connections": [{"source": c.source, "target": c.target, "factor": c.factor, "offset": c.offset}
                                for c in self.connections],
                "pantographs": [{k: v for k, v in r.__dict__.items() if v} for r in self.pantographs],
                "record": list(self.record)}

    def with_run(self, **changes) -> "Scenario":
        return replace(self, run=check_run(replace(self.run, **changes)))

    def with_evaluation(self, **changes) -> "Scenario":
        return replace(self, evaluation=check_evaluation(replace(self.evaluation, **changes)))

    def validate(self, paths: dict[str, Path]) -> dict[str, Path]:
        """Check names, causality and units against the FMUs at ``paths`` ({instance: FMU
        file}, e.g. from ``build.resolve_fmus``); returns ``paths``."""
        missing = [i.name for i in self.instances if i.name not in paths]
        if missing:
            raise ScenarioError(f"no FMU file given for instance(s) {missing}")
        infos = {i.name: model_info(paths[i.name])[2] for i in self.instances}
        users: dict[Path, list[str]] = {}
        for i in self.instances:
            if model_info(paths[i.name])[0].coSimulation.canBeInstantiatedOnlyOncePerProcess:
                users.setdefault(Path(paths[i.name]).resolve(), []).append(i.name)
        for p, names in users.items():
            if len(names) > 1:
                raise ScenarioError(f"instances {names} all use '{p.name}', whose FMU can be instantiated only "
                                    "once per process (canBeInstantiatedOnlyOncePerProcess = true): give each "
                                    "instance its own copy of the file")
        for inst in self.instances:
            vars_ = infos[inst.name]
            params = sorted(n for n, v in vars_.items() if v.causality == "parameter")
            for pname in inst.parameters:
                v = vars_.get(pname)
                if v is None or v.causality != "parameter":
                    raise ScenarioError(f"instance '{inst.name}': no parameter '{pname}'; its "
                                        f"parameters are {params}")
        seen_targets = {}
        for c in self.connections:
            (si, sv), (ti, tv) = c.split()
            for inst, var, want in ((si, sv, "output"), (ti, tv, "input")):
                if inst not in infos:
                    raise ScenarioError(f"connection {c.source} -> {c.target}: no instance '{inst}'; "
                                        f"instances are {sorted(infos)}")
                v = infos[inst].get(var)
                if v is None:
                    raise ScenarioError(f"connection {c.source} -> {c.target}: instance '{inst}' has no "
                                        f"variable '{var}'; its {want}s are {_listing(infos[inst], want)}")
                if v.causality != want:
                    raise ScenarioError(f"connection {c.source} -> {c.target}: '{inst}.{var}' is "
                                        f"{v.causality}, not an {want}; its {want}s are "
                                        f"{_listing(infos[inst], want)}")
                if v.type != "Real":
                    raise ScenarioError(f"connection {c.source} -> {c.target}: '{inst}.{var}' is "
                                        f"{v.type}; only Real variables can be connected")
            if c.target in seen_targets:
                raise ScenarioError(f"input {c.target} is connected twice (from {seen_targets[c.target]} "
                                    f"and {c.source})")
            seen_targets[c.target] = c.source
        for role in self.pantographs:
            for key in ("force", "position", "height", "uplift"):
                ref = getattr(role, key)
                if not ref:
                    continue
                inst, var = split_ref(ref)
                if inst not in infos or var not in infos[inst]:
                    raise ScenarioError(f"pantograph '{role.name}': {key} = '{ref}' is not a variable "
                                        f"of the scenario's instances")
        for ref in self.record:
            inst, var = split_ref(ref)
            v = infos.get(inst, {}).get(var)
            if v is None or v.causality != "output":
                outs = sorted(n for n, x in infos.get(inst, {}).items() if x.causality == "output")
                raise ScenarioError(f"record: '{ref}' is not an output of the scenario's instances"
                                    + (f"; the outputs of '{inst}' are {outs}" if inst in infos else
                                       f"; instances are {sorted(infos)}"))
        self.couplings(paths)
        return paths

    def warnings(self, paths: dict[str, Path]) -> list[str]:
        """What is legal but probably not meant, for a validated scenario: an output fed back
        to an input of its own instance, an instance none of whose inputs is connected. (The
        FMUs' own warnings, logged while they are set up, are added by the run.) The reader's
        notes come first."""
        out = list(self.notes)
        steps = round(self.run.stop_time / self.run.step)
        if self.run.record_every > steps:
            out.append(f"[run] record_every = {self.run.record_every} is more than the run's {steps} steps: only "
                       "t = 0 is recorded")
        for c in self.connections:
            (si, sv), (ti, tv) = c.split()
            if si == ti:
                out.append(f"connection {c.source} -> {c.target} feeds an output of '{si}' back to its own "
                           "input")
        targets = {c.target for c in self.connections}
        for inst in self.instances:
            variables = model_info(paths[inst.name])[2]
            inputs = _acting_inputs(inst, variables)
            loose = [n for n in inputs if f"{inst.name}.{n}" not in targets]
            if inputs and len(loose) == len(inputs):
                out.append(f"instance '{inst.name}': none of its inputs {inputs} is connected: they keep "
                           "their start values")
            elif any(n.startswith("F_contact_") for n in loose):
                n = _n_pantographs(inst, variables)
                out.append(f"instance '{inst.name}': {[x for x in loose if x.startswith('F_contact_')]} of its "
                           f"n_pantographs = {n} contact points not connected: those forces keep their start values")
        return out

    def couplings(self, paths: dict[str, Path]) -> list[Coupling]:
        """What every connection carries (units converted, transformation applied), in the
        order of ``connections``; refuses units that cannot be converted."""
        out = []
        for c in self.connections:
            (si, sv), (ti, tv) = c.split()
            us, ut = model_info(paths[si])[2][sv].unit, model_info(paths[ti])[2][tv].unit
            f, o, note = unit_conversion(us, ut, unit_definitions(paths[si]), unit_definitions(paths[ti]),
                                         f"connection {c.source} -> {c.target}")
            if (c.factor, c.offset) != (1.0, 0.0) and note:
                note += f", then transformed to {c.factor:g} x + {c.offset:g}"
            out.append(Coupling(c.source, c.target, c.factor * f, c.factor * o + c.offset, note))
        return out


def _n_pantographs(inst: Instance, variables: dict) -> int | None:
    """The instance's n_pantographs (its scenario value, else the FMU's start value), if it
    has that parameter."""
    if "n_pantographs" not in variables:
        return None
    n = inst.parameters.get("n_pantographs", variables["n_pantographs"].start)
    try:
        return int(n)
    except (TypeError, ValueError):
        return None


def _acting_inputs(inst: Instance, variables: dict) -> list[str]:
    """The instance's inputs, sorted, less a catenary's contact forces beyond its
    n_pantographs (they act nowhere)."""
    inputs = sorted(n for n, v in variables.items() if v.causality == "input")
    n = _n_pantographs(inst, variables)
    if n is None:
        return inputs
    return [x for x in inputs if not (x.startswith("F_contact_") and x[10:].isdigit() and int(x[10:]) > n)]


def _listing(variables: dict, causality: str) -> str:
    """The names of an instance's variables of ``causality``, for a message: sorted, a
    numbered series of three or more as one entry ('x_1..8'), the step derivatives
    (d<output>_d<input>) counted, not listed."""
    names = sorted(n for n, x in variables.items() if x.causality == causality)
    outs = [n for n, x in variables.items() if x.causality == "output"]
    ins = [n for n, x in variables.items() if x.causality == "input"]
    derivative = {f"d{o}_d{i}" for o in outs for i in ins}
    plain = [n for n in names if n not in derivative]
    n_deriv = len(names) - len(plain)
    series: dict[str, list[int]] = {}
    for n in plain:
        m = re.fullmatch(r"(.+)_(\d+)", n)
        if m:
            series.setdefault(m.group(1), []).append(int(m.group(2)))
    shown, done = [], set()
    for n in plain:
        m = re.fullmatch(r"(.+)_(\d+)", n)
        nums = sorted(series.get(m.group(1), [])) if m else []
        if m and len(nums) >= 3 and nums == list(range(nums[0], nums[-1] + 1)):
            if m.group(1) not in done:
                shown.append(f"{m.group(1)}_{nums[0]}..{nums[-1]}")
                done.add(m.group(1))
            continue
        shown.append(n)
    text = "[" + ", ".join(f"'{n}'" for n in shown) + "]"
    if n_deriv:
        text += f" and {n_deriv} step derivative{'s' if n_deriv > 1 else ''} d<output>_d<input>"
    return text


#: The longest simulated time a scenario may ask for [s] (a day: a line of 5000 km at 200 km/h).
MAX_STOP_TIME = 86_400.0
#: the span lengths [m] the evaluation's window check takes (catenaries span 20 to 100 m or so)
SPAN_LENGTH_RANGE = (1.0, 1000.0)


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_run(r: RunSettings) -> RunSettings:
    def bad(key, val, rng):
        raise ScenarioError(f"[run] {key} must be {rng} (got {val!r})")
    if not (_number(r.stop_time) and 0 < r.stop_time <= MAX_STOP_TIME):
        bad("stop_time", r.stop_time, f"in (0, {MAX_STOP_TIME:g}] s")
    if not (_number(r.step) and 0 < r.step <= r.stop_time):
        bad("step", r.step, "in (0, stop_time] s")
    if r.algorithm not in ALGORITHMS:
        bad("algorithm", r.algorithm, f"one of {list(ALGORITHMS)}")
    if not (_number(r.tolerance) and 0 < r.tolerance < 1):
        bad("tolerance", r.tolerance, "in (0, 1)")
    if not (isinstance(r.max_iterations, int) and not isinstance(r.max_iterations, bool) and r.max_iterations >= 1):
        bad("max_iterations", r.max_iterations, "an integer >= 1")
    if not (_number(r.relaxation) and 0 < r.relaxation <= 1.5):
        bad("relaxation", r.relaxation, "in (0, 1.5]")
    if not (_number(r.error_tolerance) and 0 < r.error_tolerance < 1):
        bad("error_tolerance", r.error_tolerance, "in (0, 1)")
    if r.max_step is not None and not (_number(r.max_step) and r.step <= r.max_step <= r.stop_time):
        bad("max_step", r.max_step, "in [step, stop_time] s")
    if not isinstance(r.error_estimate, bool):
        bad("error_estimate", r.error_estimate, "true or false")
    if r.acceleration not in ACCELERATIONS:
        bad("acceleration", r.acceleration, f"one of {list(ACCELERATIONS)}")
    if not (isinstance(r.record_every, int) and not isinstance(r.record_every, bool) and r.record_every >= 1):
        bad("record_every", r.record_every, "an integer >= 1")
    for key, unit in (("force_limit", "N"), ("height_limit", "m")):
        if not (_number(getattr(r, key)) and getattr(r, key) > 0):
            bad(key, getattr(r, key), f"a number > 0 {unit}")
    for key in ("call_timeout", "setup_timeout"):
        if not (_number(getattr(r, key)) and 0.01 <= getattr(r, key) <= MAX_STOP_TIME):
            bad(key, getattr(r, key), f"in [0.01, {MAX_STOP_TIME:g}] s")
    if not (isinstance(r.order, (list, tuple)) and all(isinstance(o, str) for o in r.order)):
        bad("order", r.order, "a list of instance names")
    return replace(r, stop_time=float(r.stop_time), step=float(r.step), order=tuple(r.order),
                   force_limit=float(r.force_limit), height_limit=float(r.height_limit),
                   call_timeout=float(r.call_timeout), setup_timeout=float(r.setup_timeout))


def check_evaluation(evaluation: Evaluation) -> Evaluation:
    """``evaluation`` if its window and low-pass can be used, else a one-line ScenarioError."""
    for key in ("start", "end", "lowpass_hz", "span_length"):
        val = getattr(evaluation, key)
        if not (val is None and key in ("end", "span_length")) and not _number(val):
            raise ScenarioError(f"[evaluation] {key} must be a finite number (got {val!r})")
    if evaluation.start < 0:
        raise ScenarioError(f"[evaluation] start must be >= 0 s (got {evaluation.start!r})")
    if evaluation.end is not None and not evaluation.end > evaluation.start:
        raise ScenarioError(f"[evaluation] end must be after start ({evaluation.start!r} s) (got {evaluation.end!r})")
    if not 0.1 <= evaluation.lowpass_hz <= 1e4:
        raise ScenarioError(f"[evaluation] lowpass_hz must be in [0.1, 10000] Hz (got {evaluation.lowpass_hz})")
    lo, hi = SPAN_LENGTH_RANGE
    if evaluation.span_length is not None and not (isinstance(evaluation.span_length, (int, float))
                                                   and lo <= evaluation.span_length <= hi):
        raise ScenarioError(f"[evaluation] span_length must be in [{lo:g}, {hi:g}] m, a catenary's span "
                            f"(got {evaluation.span_length!r})")
    if evaluation.filter not in FILTERS:
        raise ScenarioError(f"[evaluation] filter must be one of {list(FILTERS)} (got {evaluation.filter!r})")
    lo, hi = FILTER_ORDERS
    order = evaluation.filter_order
    if isinstance(order, bool) or not isinstance(order, int) or not lo <= order <= hi:
        raise ScenarioError(f"[evaluation] filter_order must be an integer in [{lo}, {hi}] (got {order!r})")
    return evaluation
