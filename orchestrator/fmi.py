"""A thin, fast handle on one FMI 2.0 co-simulation instance (fmpy's ``FMU2Slave``).

Value references and ctypes buffers are prepared once, so a step of the master costs a few
foreign calls and no Python-level conversions. Messages the FMU logs are collected and
attached to the errors raised.
"""
from __future__ import annotations

import ctypes
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, defaultCallbacks, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, fmi2FMUstate, fmi2Real, fmi2ValueReference)

from pcosim_base import InputError

__all__ = ["FmuError", "FmuRefusedError", "Variable", "UnitDefinition", "FmuInstance", "model_info",
           "unit_definitions"]

_STATUS = ["ok", "warning", "discard", "error", "fatal", "pending"]

# fmpy's native logger proxy (which formats the variadic message) keeps one Python logger for
# the whole process, so every instance shares one callback table that dispatches the
# messages by instance name.
_MESSAGES: dict[str, list[str]] = {}

#: the unzip folders of FMUs that can be instantiated only once per process and have been
_INSTANTIATED_ONCE: set[str] = set()


def _dispatch(env, instance_name, status, category, message):
    name = instance_name.decode("utf-8", "replace") if isinstance(instance_name, bytes) else str(instance_name)
    text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
    label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
    _MESSAGES.setdefault(name, []).append(f"[{label}] {text}")


def _memory_functions():
    """The C library's calloc and free as FMI's memory callbacks (fmpy's defaults route every
    allocation of an FMU through Python); fmpy's where the C library is not found."""
    import ctypes.util
    from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "msvcrt")
        return (ctypes.cast(libc.calloc, fmi2CallbackAllocateMemoryTYPE),
                ctypes.cast(libc.free, fmi2CallbackFreeMemoryTYPE))
    except (OSError, AttributeError, TypeError):  # pragma: no cover - no C library by name
        return defaultCallbacks.allocateMemory, defaultCallbacks.freeMemory


_CALLBACKS = fmi2CallbackFunctions()
_CALLBACKS.allocateMemory, _CALLBACKS.freeMemory = _memory_functions()
_LOGGER = fmi2CallbackLoggerTYPE(_dispatch)
try:
    from fmpy.logging import addLoggerProxy
except ImportError:  # pragma: no cover - an fmpy without its logging proxy
    warnings.warn("fmpy has no logging proxy: FMU messages with format arguments arrive unformatted",
                  RuntimeWarning, stacklevel=1)
    addLoggerProxy = None


def _own_the_logger() -> None:
    """Make :func:`_dispatch` the logger of fmpy's native proxy again: the proxy keeps one
    logger for the whole process, and any other user of fmpy in this process (its
    ``simulate_fmu``, say) may have made its own the one since."""
    _CALLBACKS.logger = _LOGGER
    if addLoggerProxy is not None:
        addLoggerProxy(ctypes.byref(_CALLBACKS))


_own_the_logger()


class FmuError(RuntimeError):
    """An FMU call failed; ``messages`` holds what the FMU logged."""

    def __init__(self, instance: str, what: str, messages: list[str], time: float | None = None):
        self.instance, self.what, self.messages, self.time = instance, what, messages, time
        reason = messages[-1] if messages else "no message logged"
        at = f" at t = {time:.6g} s" if time is not None else ""
        super().__init__(f"instance '{instance}'{at}: {reason}")


class FmuRefusedError(FmuError, InputError):
    """An FMU refused its set-up: it could not be instantiated, or a parameter or the
    initialisation with the given parameters failed (an error of the input, not of a run)."""


@dataclass(frozen=True)
class Variable:
    name: str
    vr: int
    type: str  # Real, Integer, Boolean, String, Enumeration
    causality: str
    variability: str
    unit: str
    start: object
    description: str
    items: tuple = ()  # an Enumeration's (name, value) pairs


@dataclass(frozen=True)
class UnitDefinition:
    """A unit of an FMU's UnitDefinitions: SI value = factor * value + offset, in the base
    units kg, m, s, A, K, mol, cd, rad with these exponents."""

    name: str
    exponents: tuple[int, ...]
    factor: float = 1.0
    offset: float = 0.0


def _unit_definitions(md) -> dict[str, UnitDefinition]:
    out = {}
    for u in md.unitDefinitions or []:
        b = u.baseUnit
        if b is None:
            continue
        exps = tuple(int(getattr(b, k) or 0) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"))
        out[u.name] = UnitDefinition(u.name, exps, float(b.factor if b.factor is not None else 1.0),
                                     float(b.offset if b.offset is not None else 0.0))
    return out


@lru_cache(maxsize=32)
def _extracted(path: str, mtime: float) -> tuple:
    try:
        md = read_model_description(path)
    except Exception as exc:  # fmpy raises many kinds for a file that is not an FMU
        problems = getattr(exc, "problems", None)  # fmpy's ValidationError lists them
        why = f"its modelDescription.xml is not valid: {problems[0]}" if problems else str(exc)
        raise InputError(f"FMU file '{path}' cannot be read: {why}".splitlines()[0]) from exc
    if md.coSimulation is None:
        raise InputError(f"'{path}' is not a co-simulation FMU")
    variables = {}
    for v in md.modelVariables:
        dt = v.declaredType
        unit = v.unit or (dt.unit if dt is not None else "") or ""
        items = tuple((it.name, int(it.value)) for it in (dt.items if dt is not None and dt.items else []))
        variables[v.name] = Variable(v.name, v.valueReference, v.type, v.causality,
                                     v.variability, unit, v.start, v.description or "", items)
    try:
        unzip = extract(path)
    except OSError as exc:  # a full or limited temporary folder
        raise InputError(f"FMU file '{path}' cannot be unpacked into the temporary folder: "
                         f"{exc.strerror or exc}") from None
    return md, unzip, variables, _unit_definitions(md)


def model_info(path: str | Path):
    """(model description, unzip folder, {name: Variable}) of an FMU file (cached)."""
    return _info(path)[:3]


def unit_definitions(path: str | Path) -> dict[str, UnitDefinition]:
    """The units an FMU defines in its UnitDefinitions, by name (cached)."""
    return _info(path)[3]


def _info(path: str | Path):
    p = Path(path)
    if not p.is_file():
        raise InputError(f"FMU file '{p}' does not exist")
    return _extracted(str(p.resolve()), p.stat().st_mtime)


class FmuInstance:
    """One instantiated FMU with typed parameter setting and fast real I/O."""

    def __init__(self, name: str, path: str | Path, logging_on: bool = True) -> None:
        self.name, self.path = name, Path(path)
        self.md, unzip, self.variables = model_info(path)
        self.messages: list[str] = []
        _MESSAGES[name] = self.messages  # this instance now receives the messages of its name
        cs = self.md.coSimulation
        self.can_get_set_state = bool(cs.canGetAndSetFMUstate)
        library = str(Path(unzip).resolve())
        if cs.canBeInstantiatedOnlyOncePerProcess and library in _INSTANTIATED_ONCE:
            raise FmuRefusedError(name, "instantiate", [
                f"the FMU '{self.path.name}' can be instantiated only once per process "
                "(canBeInstantiatedOnlyOncePerProcess = true) and has been already: run it in a "
                "process of its own, or give each instance its own copy of the file"])
        try:
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzip,
                                 modelIdentifier=cs.modelIdentifier, instanceName=name)
        except Exception as exc:  # fmpy raises a bare Exception for a missing or unloadable library
            raise FmuRefusedError(name, "instantiate", [
                f"the FMU '{self.path.name}' could not be instantiated: its binary for this platform "
                f"cannot be loaded ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"]) from None
        _own_the_logger()
        try:
            self.fmu.instantiate(callbacks=_CALLBACKS, loggingOn=logging_on)
        except Exception:  # fmpy raises a bare Exception when fmi2Instantiate returns NULL
            why = self.errors() or [f"the FMU '{self.path.name}' could not be instantiated"]
            if cs.needsExecutionTool:
                why[-1] += " (it needs an execution tool, needsExecutionTool = true: is that tool installed?)"
            raise FmuRefusedError(name, "instantiate", why) from None
        if cs.canBeInstantiatedOnlyOncePerProcess:
            _INSTANTIATED_ONCE.add(library)
        self._do_step = self._raw("fmi2DoStep")
        if self.can_get_set_state:
            self._get_state = self._raw("fmi2GetFMUstate")
            self._set_state = self._raw("fmi2SetFMUstate")
            self._free_state = self._raw("fmi2FreeFMUstate")
        self.time: float | None = None
        self.failed = False
        self.in_call = ""  # the FMI call under way, for the watchdog's message
        self.initialized = False  # out of initialisation mode (so fmi2Terminate is allowed)

    # -- logging and calls ------------------------------------------------------------------
    def errors(self) -> list[str]:
        """Logged messages of status error or fatal, without the status tag."""
        out = []
        for m in self.messages:
            if m.startswith("[error]") or m.startswith("[fatal]"):
                text = m.split("] ", 1)[1]
                if "py exception" not in text.lower() and text.strip() != "unknown error":
                    out.append(text)
        return out

    def warnings(self) -> list[str]:
        """Logged messages of status warning, without the status tag."""
        return [m.split("] ", 1)[1] for m in self.messages if m.startswith("[warning]")]

    def _call(self, what, fn, *args, error: type[FmuError] = FmuError, **kwargs):
        try:
            return fn(*args, **kwargs)
        except FMICallException as exc:
            self.failed = True
            errs = self.errors() or [str(exc)]
            raise error(self.name, what, errs, self.time) from None

    # -- variables ----------------------------------------------------------------------------
    def var(self, name: str) -> Variable:
        try:
            return self.variables[name]
        except KeyError:
            raise FmuRefusedError(self.name, "variable", [f"no variable '{name}'; its variables are "
                                                          f"{sorted(self.variables)}"]) from None

    def set_parameters(self, values: dict) -> None:
        """Set parameters by name, each with the type the FMU declares (before initialisation)."""
        for name, value in values.items():
            v = self.var(name)
            if v.causality not in ("parameter", "input"):
                raise FmuRefusedError(self.name, f"set {name}", [
                    f"'{name}' is {v.causality}, not a parameter; parameters are "
                    f"{sorted(self.parameter_names())}"])
            what, refused = f"set {name}", FmuRefusedError
            if v.type == "Enumeration":
                value = self._enumeration_value(v, value)
            try:
                if isinstance(value, bool) and v.type in ("Real", "Integer"):
                    raise ValueError
                if v.type == "Real":
                    self._call(what, self.fmu.setReal, [v.vr], [float(value)], error=refused)
                elif v.type in ("Integer", "Enumeration"):
                    if float(value) != int(value):
                        raise ValueError
                    self._call(what, self.fmu.setInteger, [v.vr], [int(value)], error=refused)
                elif v.type == "Boolean":
                    if not isinstance(value, bool):
                        raise ValueError
                    self._call(what, self.fmu.setBoolean, [v.vr], [value], error=refused)
                else:
                    self._call(what, self.fmu.setString, [v.vr], [str(value)], error=refused)
            except (TypeError, ValueError) as exc:
                if isinstance(exc, FmuError):
                    raise
                article = "an" if v.type[0] in "AEIOU" else "a"
                raise FmuRefusedError(self.name, what, [f"parameter '{name}' must be {article} {v.type} "
                                                        f"(got {value!r})"]) from None

    def _enumeration_value(self, v: Variable, value):
        """An Enumeration parameter's value: one of its items, by name or by value."""
        names = dict(v.items)
        if isinstance(value, str) and value in names:
            return names[value]
        if not isinstance(value, bool) and isinstance(value, int) and (not names or value in names.values()):
            return value
        raise FmuRefusedError(self.name, f"set {v.name}", [
            f"parameter '{v.name}' must be one of its items {[n for n, _ in v.items]} (by name or "
            f"value {sorted(names.values())}) (got {value!r})"])

    def parameter_names(self) -> list[str]:
        return [n for n, v in self.variables.items() if v.causality == "parameter"]

    def real_accessor(self, names: list[str]):
        """(getter, setter) closures for a fixed list of Real variables, using ctypes buffers."""
        vrs = [self.var(n).vr for n in names]
        n = len(vrs)
        vr_arr = (fmi2ValueReference * n)(*vrs)
        buf = (fmi2Real * n)()
        comp = self.fmu.component
        get_fn, set_fn = self._raw("fmi2GetReal"), self._raw("fmi2SetReal")

        def get() -> list[float]:
            if get_fn(comp, vr_arr, n, buf) > 1:
                self.failed = True
                raise FmuError(self.name, "getReal", self.errors() or ["fmi2GetReal failed"], self.time)
            return buf[:]

        def set_(values) -> None:
            buf[:] = values
            if set_fn(comp, vr_arr, n, buf) > 1:
                self.failed = True
                raise FmuError(self.name, "setReal", self.errors() or ["fmi2SetReal failed"], self.time)

        return get, set_

    # -- life cycle ---------------------------------------------------------------------------
    def enter_initialization(self, start_time: float = 0.0) -> None:
        self._call("setupExperiment", self.fmu.setupExperiment, startTime=start_time, error=FmuRefusedError)
        self._call("enterInitializationMode", self.fmu.enterInitializationMode, error=FmuRefusedError)

    def exit_initialization(self) -> None:
        self.in_call = "exitInitializationMode"
        self._call("exitInitializationMode", self.fmu.exitInitializationMode, error=FmuRefusedError)
        self.in_call = ""
        self.initialized = True

    def _raw(self, fname: str):
        """The bare ctypes function (fmpy's wrapper adds Python work to every call)."""
        return self.fmu._functions[fname]

    def do_step(self, t: float, h: float) -> None:
        self.time = t
        self.in_call = "doStep"  # left set when the call does not return cleanly
        status = self._do_step(self.fmu.component, t, h, 1)
        if status > 1:
            if status == 2:  # fmi2Discard: the instance survives, it could not complete the step
                why = self.errors() or [f"it could not complete the step from t = {t:.6g} s "
                                        "(fmi2DoStep returned fmi2Discard)"]
                raise FmuError(self.name, "doStep", why, t + h)
            self.failed = True
            raise FmuError(self.name, "doStep", self.errors() or [f"fmi2DoStep failed ({_STATUS[min(status, 5)]})"],
                           t + h)
        self.in_call = ""

    def get_state(self):
        state = fmi2FMUstate()
        if self._get_state(self.fmu.component, ctypes.byref(state)) > 1:
            self.failed = True
            raise FmuError(self.name, "getFMUstate", self.errors() or ["fmi2GetFMUstate failed"], self.time)
        return state

    def set_state(self, state) -> None:
        if self._set_state(self.fmu.component, state) > 1:
            self.failed = True
            raise FmuError(self.name, "setFMUstate", self.errors() or ["fmi2SetFMUstate failed"], self.time)

    def free_state(self, state) -> None:
        if self._free_state(self.fmu.component, ctypes.byref(state)) > 1:
            self.failed = True
            raise FmuError(self.name, "freeFMUstate", self.errors() or ["fmi2FreeFMUstate failed"], self.time)

    def close(self) -> None:
        """Terminate and free the instance, unless one of its calls failed: pythonfmu (0.7)
        releases its Python objects when a call fails and again when the instance is freed,
        which corrupts the host's memory; a failed instance is left allocated instead."""
        if getattr(self, "_closed", False):
            return
        self._closed = True
        if self.failed:
            return
        for fn in (self.fmu.terminate, self.fmu.freeInstance) if self.initialized else (self.fmu.freeInstance,):
            try:
                fn()
            except FMICallException as exc:  # the run's results stand; say what went wrong
                warnings.warn(f"instance '{self.name}': {fn.__name__} failed: "
                              f"{(self.errors() or [str(exc)])[-1]}", RuntimeWarning, stacklevel=2)
