"""The FMI 2.0 call rules of every pcosim pythonfmu FMU, and :class:`StateAndRealIO`, the
mixin that puts them around each entry point.

Statuses: pythonfmu 0.7's wrapper turns every exception into fmi2Fatal and a ``do_step``
returning False into fmi2Discard; it has no path to fmi2Error. So a refused or failed
``fmi2DoStep`` returns fmi2Discard (the instance survives; after a model failure it refuses
further steps until a saved FMU state is restored or it is reset), and every other refused
call raises: fmi2Fatal, with the reason logged (status error) first. The instance stays
usable after a refused call. The FMI state machine (the Reference FMUs' rules) is enforced
here, with two leniencies: the getters answer in every state (start values before
initialisation) and fmi2Terminate is accepted in every state.
"""
from __future__ import annotations

import functools
import itertools
import math
import os

from pythonfmu.enums import Fmi2Status

from .states import SETTABLE_IN, WHERE, Refused, fail, require_state, set_state
from .variables import INPUT_LIMIT, attribute_name, get_reals, not_settable, restore, set_reals, snapshot
from .wrapper import balance_failed_call, guard_library_exit

__all__ = ["StateAndRealIO", "bad_input", "Fmi2Status"]

def bad_input(slave):
    """The first Real input that is not finite or beyond ``INPUT_LIMIT``, described; else None."""
    limit = getattr(slave, "INPUT_LIMIT", INPUT_LIMIT)
    for name, a, unit in slave.__dict__.get("_checked_inputs", ()):
        x = getattr(slave, a)
        if not -limit <= x <= limit:
            u = f" {unit}" if unit else ""
            why = "is not finite" if not math.isfinite(x) else f"is beyond \u00b1{limit:g}{u}"
            return f"input '{name}' = {x!r}{u} {why}"
    return None


def _logged_error(slave, since: int) -> bool:
    """Whether a message of status error or worse was logged since the queue had ``since``."""
    return any(int(m.status) >= int(Fmi2Status.error) for m in slave.log_queue[since:])


def _describe(exc: BaseException) -> str:
    """An exception for the log: a refused value (ValueError, as the physics packages' input
    errors) by its message alone, which names the parameter and the valid range; any other
    with its type."""
    text = str(exc)
    if isinstance(exc, ValueError) and text:
        return text
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _setup_experiment(slave, fn, start_time, stop_time=None, tolerance=None):
    require_state(slave, "fmi2SetupExperiment", "instantiated")
    if not math.isfinite(start_time):
        raise Refused(slave, "fmi2SetupExperiment", f"the start time must be finite (got {start_time!r})")
    fn(slave, start_time, stop_time, tolerance)
    slave._fmi_next_t = float(start_time)


def _enter_initialization_mode(slave, fn):
    require_state(slave, "fmi2EnterInitializationMode", "instantiated")
    fn(slave)
    set_state(slave, "initialization")


def _exit_initialization_mode(slave, fn):
    require_state(slave, "fmi2ExitInitializationMode", "initialization")
    bad = bad_input(slave)
    if bad is not None:
        fail(slave, f"{bad} when initialisation ended")
        raise Refused(slave, "fmi2ExitInitializationMode", bad)
    since = len(slave.log_queue)
    try:
        fn(slave)
    except BaseException as exc:
        why = _describe(exc) if isinstance(exc, ValueError) else f"fmi2ExitInitializationMode failed: {_describe(exc)}"
        fail(slave, why)
        if not _logged_error(slave, since):
            slave.log(why, Fmi2Status.error)
        raise
    set_state(slave, "stepping")
    slave._fmi_h0 = None


def _refuse_step(slave, reason: str) -> bool:
    slave.log(f"fmi2DoStep refused: {reason}", Fmi2Status.error)
    return False


def _do_step(slave, fn, current_time, step_size):
    d = slave.__dict__
    state = d.get("_fmi_state", "instantiated")
    if state != "stepping":
        return _refuse_step(slave, WHERE[state](slave))
    if not (math.isfinite(step_size) and step_size > 0.0):
        return _refuse_step(slave, f"the communication step size must be finite and > 0 s (got {step_size!r})")
    h0 = d.get("_fmi_h0")
    expected = d.get("_fmi_next_t")
    if not math.isfinite(current_time) or (
            expected is not None and abs(current_time - expected) > 1e-9 * max(1.0, abs(expected))):
        after = "the start time" if d.get("_fmi_h0") is None else "the end of the last step"
        return _refuse_step(slave, f"the communication point t = {current_time!r} s does not continue from "
                                   f"{after}, t = {expected!r} s")
    bad = bad_input(slave)
    if bad is not None:
        return _refuse_step(slave, f"{bad} at t = {current_time:.6g} s")
    since = len(slave.log_queue)
    try:
        done = fn(slave, current_time, step_size)
    except BaseException as exc:  # the model stopped part-way: its state is not trusted any more
        reason = f"the step from t = {current_time:.6g} s failed: {_describe(exc)}"
        if not _logged_error(slave, since):
            slave.log(f"fmi2DoStep failed: {reason}", Fmi2Status.error)
        fail(slave, reason)
        if not isinstance(exc, Exception):  # KeyboardInterrupt, SystemExit: not for the FMU to stop
            raise
        return False
    if done:
        slave._fmi_next_t = current_time + step_size
        if h0 is None:
            slave._fmi_h0 = float(step_size)
    return done


def _terminate(slave, fn):
    """Accepted in every state, a clean-up call hosts make whatever happened before (refused,
    it could only be fmi2Fatal, after which a host frees nothing): it ends stepping."""
    if slave.__dict__.get("_fmi_state") == "stepping":
        fn(slave)
    set_state(slave, "terminated")


def _setter(call: str, kind: str):
    def set_values(slave, fn, vrs, values):
        allowed = slave._settable_now if kind == "Real" else None
        for vr in vrs:
            info = slave._var_info.get(vr)
            ok = (vr in allowed) if allowed is not None else (
                info is not None and info[1] == kind and slave.__dict__.get("_fmi_state", "instantiated") in
                SETTABLE_IN.get((info[2], None if info[2] == "input" else info[3]), ()))
            if not ok:
                raise Refused(slave, call, not_settable(slave, vr, kind))
        return fn(slave, vrs, values)
    return set_values


def _get_fmu_state(slave, fn):
    state = fn(slave)
    if isinstance(state, dict):
        d = slave.__dict__
        state["fmi"] = {"owner": d.get("_pcosim_token"), "state": d.get("_fmi_state", "instantiated"),
                        "next_t": d.get("_fmi_next_t"), "h0": d.get("_fmi_h0"),
                        "failure": d.get("_fmi_failure")}
    return state


def _set_fmu_state(slave, fn, state):
    fmi = state.get("fmi") if isinstance(state, dict) else None
    if fmi is None:
        why = state.get("pcosim_unusable") if isinstance(state, dict) else None
        raise Refused(slave, "fmi2SetFMUstate", why or "this is not an FMU state of this FMU")
    if fmi["owner"] != slave.__dict__.get("_pcosim_token"):
        raise Refused(slave, "fmi2SetFMUstate", "the FMU state was saved from another instance")
    since = len(slave.log_queue)
    try:
        fn(slave, state)
    except BaseException as exc:
        fail(slave, f"fmi2SetFMUstate failed: {_describe(exc)}")
        if not _logged_error(slave, since):
            slave.log(f"fmi2SetFMUstate failed: {_describe(exc)}", Fmi2Status.error)
        raise
    set_state(slave, fmi["state"])
    slave._fmi_next_t, slave._fmi_h0 = fmi["next_t"], fmi["h0"]
    if fmi["failure"] is not None:
        slave._fmi_failure = fmi["failure"]


def _passthrough(slave, fn, *args):
    return fn(slave, *args)


def _get_real(slave, fn, vrs):
    """After a failure only the values as they are (what a subclass computes on demand,
    from a model that failed or was never built, is not asked for)."""
    if slave.__dict__.get("_fmi_state") == "error":
        return get_reals(slave, vrs)
    return fn(slave, vrs)


#: the methods pythonfmu's wrapper calls on an instance -> what runs around them
_ENTRY_POINTS = {
    "setup_experiment": _setup_experiment,
    "enter_initialization_mode": _enter_initialization_mode,
    "exit_initialization_mode": _exit_initialization_mode,
    "do_step": _do_step,
    "terminate": _terminate,
    "set_real": _setter("fmi2SetReal", "Real"),
    "set_integer": _setter("fmi2SetInteger", "Integer"),
    "set_boolean": _setter("fmi2SetBoolean", "Boolean"),
    "set_string": _setter("fmi2SetString", "String"),
    "get_real": _get_real,
    "get_integer": _passthrough,
    "get_boolean": _passthrough,
    "get_string": _passthrough,
    "_get_fmu_state": _get_fmu_state,
    "_set_fmu_state": _set_fmu_state,
}
_FMI_NAMES = {"setup_experiment": "fmi2SetupExperiment", "enter_initialization_mode": "fmi2EnterInitializationMode",
              "exit_initialization_mode": "fmi2ExitInitializationMode", "do_step": "fmi2DoStep",
              "terminate": "fmi2Terminate", "set_real": "fmi2SetReal", "set_integer": "fmi2SetInteger",
              "set_boolean": "fmi2SetBoolean", "set_string": "fmi2SetString", "get_real": "fmi2GetReal",
              "get_integer": "fmi2GetInteger", "get_boolean": "fmi2GetBoolean", "get_string": "fmi2GetString",
              "_get_fmu_state": "fmi2GetFMUstate", "_set_fmu_state": "fmi2SetFMUstate"}


def _guarded(name: str, fn):
    """``fn`` (an FMI entry point) with the call rules around it, and every exception that
    leaves it balanced for the wrapper. A call made from inside another (``super()``) runs
    ``fn`` alone."""
    rules, fmi_name = _ENTRY_POINTS[name], _FMI_NAMES[name]

    @functools.wraps(fn)
    def call(self, *args):
        d = self.__dict__
        if d.get("_fmi_busy"):
            return fn(self, *args)
        d["_fmi_busy"] = True
        since = len(self.log_queue)
        try:
            return rules(self, fn, *args)
        except BaseException as exc:
            if not isinstance(exc, Refused) and not _logged_error(self, since):
                self.log(f"{fmi_name} failed: {_describe(exc)}", Fmi2Status.error)
            balance_failed_call(self)
            raise
        finally:
            d["_fmi_busy"] = False

    call._pcosim_guarded = True
    return call


def _guard_entry_points(cls) -> None:
    for name in _ENTRY_POINTS:
        fn = cls.__dict__.get(name)
        if callable(fn) and not getattr(fn, "_pcosim_guarded", False):
            setattr(cls, name, _guarded(name, fn))


_TOKENS = itertools.count(1)


class StateAndRealIO:
    """Mixin for the pcosim FMU classes: the FMI call rules on every entry point (its own and
    a subclass's), Real I/O by value reference, and fmi2Get/SetFMUstate covering the inputs,
    outputs and the model's whole internal state (``self.model``).

    A subclass may set ``INPUT_LIMIT`` (the largest input magnitude a step accepts)."""

    INPUT_LIMIT = INPUT_LIMIT

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        _guard_entry_points(cls)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        d = self.__dict__
        d["_pcosim_native"] = "logger" in kwargs  # created by the wrapper (it passes its logger)
        d["_pcosim_token"] = next(_TOKENS)
        d["_fmi_state"] = "instantiated"
        d["_fmi_next_t"] = None
        d["_fmi_h0"] = None
        if d["_pcosim_native"] and self.resources:
            guard_library_exit(os.path.abspath(self.resources))

    def log(self, msg: str, status=Fmi2Status.ok, category=None, debug=None):
        """Log ``msg`` as it reads: FMI hosts format a logged message as a printf format, so
        its percent signs are doubled."""
        super().log(str(msg).replace("%", "%%"), status, category, debug)

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        super().setup_experiment(start_time, stop_time, tolerance)

    def enter_initialization_mode(self):
        super().enter_initialization_mode()

    def exit_initialization_mode(self):
        super().exit_initialization_mode()

    def terminate(self):
        super().terminate()

    def get_real(self, vrs):
        return get_reals(self, vrs)

    def set_real(self, vrs, values):
        set_reals(self, vrs, values)

    def get_integer(self, vrs):
        return super().get_integer(vrs)

    def set_integer(self, vrs, values):
        super().set_integer(vrs, values)

    def get_boolean(self, vrs):
        return super().get_boolean(vrs)

    def set_boolean(self, vrs, values):
        super().set_boolean(vrs, values)

    def get_string(self, vrs):
        return super().get_string(vrs)

    def set_string(self, vrs, values):
        super().set_string(vrs, values)

    def _get_fmu_state(self):
        return snapshot(self, self.TABLE, self.model)

    def _set_fmu_state(self, state):
        restore(self, state, self.model)

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        """Serialised FMU states are not supported (canSerializeFMUstate = false): empty
        bytes. The wrapper calls this with no instance to charge a failure to, so it never
        raises."""
        return b""

    @staticmethod
    def _fmu_state_from_bytes(data) -> dict:
        """A state fmi2SetFMUstate refuses, with the reason (never raises, see above)."""
        return {"pcosim_unusable": "serialised FMU states are not supported (canSerializeFMUstate = false)"}

    def check_parameters(self) -> None:
        """Every Real parameter finite, else ValueError naming it (what the FMU logs)."""
        for name, caus, _, _, _, start in self.TABLE:
            if caus == "parameter" and isinstance(start, float):
                value = getattr(self, attribute_name(name))
                if not math.isfinite(value):
                    raise ValueError(f"parameter '{name}' must be a finite number (got {value})")


_guard_entry_points(StateAndRealIO)
