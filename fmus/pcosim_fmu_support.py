"""Shared helpers bundled into every pcosim FMU (pythonfmu): variable tables, state
snapshots, the FMI 2.0 call rules, and work-arounds for faults of pythonfmu 0.7's native
wrapper (``libpythonfmu-export``, the FMU's shared library).

Each FMU class declares ``TABLE``: rows of (name, causality, variability, unit, description,
start), and ``DEPENDENCIES``: for each output the inputs it depends on directly. The build
reads both to write units and the model structure into modelDescription.xml (pythonfmu
writes neither).

The wrapper's faults, and what this module does about them:

* Its loader (``findClass``) releases the FMU script's module dict once more than it
  acquired it, on every instantiation: :func:`pin_globals`, called at the end of each
  script, adds the reference it takes away.
* When a Python method it calls raises, it releases the instance, its class and its log
  queue (``cleanPyObject``) but keeps the pointers, uses them in every later call and
  releases them again in ``fmi2FreeInstance``. Every exception leaving an FMI entry point
  of a :class:`StateAndRealIO` class first adds one reference to each of the three
  (:func:`_balance_failed_call`), so that release leaves the instance intact.
* Its library destructor, run at process exit, assigns to a ``std::shared_ptr`` that the
  C++ static destructors have already destroyed, which writes into freed heap memory (the
  host then aborts: "corrupted double-linked list", or crashes, depending on the heap
  layout). :func:`pin_globals` registers an ``atexit`` hook that empties that pointer
  (``finalizePythonInterpreter``) while it is still alive, so the late assignment finds
  nothing to release.

Statuses: the wrapper turns every exception into fmi2Fatal and a ``do_step`` returning
False into fmi2Discard; it has no path to fmi2Error. So a refused or failed ``fmi2DoStep``
returns fmi2Discard (the instance survives; after a model failure it refuses further steps
until a saved FMU state is restored or it is reset), and every other refused call raises:
fmi2Fatal, with the reason logged (status error) first. The instance stays usable after a
refused call. The FMI state machine (the Reference FMUs' rules) is enforced in Python, with
two leniencies: the getters answer in every state (start values before initialisation) and
fmi2Terminate is accepted in every state.
"""
from __future__ import annotations

import atexit
import ctypes
import functools
import glob
import itertools
import math
import os
import sys

from pythonfmu import Boolean, Fmi2Causality, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

__all__ = ["register_table", "Fmi2Status", "snapshot", "restore", "LumpedPantographSlave",
           "pin_globals", "hold_mode", "get_reals", "set_reals", "CATENARY_INTERFACE", "contact_parameters",
           "StateAndRealIO", "INPUT_LIMIT", "CATENARY_DERIVATIVES", "step_derivative_rows",
           "MAX_PANTOGRAPHS", "CATENARY_POINT_OUTPUTS", "contact_offsets_of", "write_points", "contact_inputs",
           "add_step_derivatives"]


# --- work-arounds for the native wrapper ----------------------------------------------------------

_incref = ctypes.pythonapi.Py_IncRef
_incref.argtypes = [ctypes.py_object]
_incref.restype = None

#: shared libraries whose ``finalizePythonInterpreter`` runs at exit, by path
_EXIT_HOOKS: dict = {}
_SEARCHED: set = set()


def pin_globals(module_globals: dict) -> None:
    """Add one reference to an FMU script's module dict, never released; and arrange for the
    FMU's shared library (if this script was loaded by it) to be made safe for process exit.

    pythonfmu's loader executes the script against the module's dict and releases that dict
    once more than it acquired it, on every instantiation. A script calls this function at
    its end, which runs on every instantiation too and balances that release (the first
    instantiation runs the script twice, import and execution: one reference is surplus).
    """
    _incref(module_globals)
    script = module_globals.get("__file__")
    if script:
        _guard_library_exit(os.path.dirname(os.path.abspath(script)))


def _guard_library_exit(resources: str) -> None:
    """Register the ``finalizePythonInterpreter`` of the loaded FMU library next to the
    ``resources`` folder (``<fmu>/binaries/<platform>/*.so``) to run at exit.

    The wrapper keeps its Python-state object in a static ``std::shared_ptr`` and empties it
    in a library destructor that the C runtime calls after the C++ static destructors, once
    the pointer is destroyed: the assignment then releases a freed control block. Emptied
    beforehand, it holds nothing and the late assignment does nothing. In a Python host,
    Python's exit handlers run before the C runtime's; where the wrapper started Python
    itself (a C host), they run inside the static destructor's release of that object,
    where emptying the pointer once more only drops a count already at zero. Only a
    library already loaded is registered."""
    if not sys.platform.startswith("linux") or resources in _SEARCHED:
        return
    _SEARCHED.add(resources)
    for lib in sorted(glob.glob(os.path.join(os.path.dirname(resources), "binaries", "*", "*.so"))):
        if lib in _EXIT_HOOKS:
            continue
        try:
            fn = ctypes.CDLL(lib, mode=os.RTLD_NOLOAD | os.RTLD_LAZY).finalizePythonInterpreter
        except (OSError, AttributeError):  # not loaded in this process, or not pythonfmu's
            continue
        fn.argtypes, fn.restype = [], None
        if not _EXIT_HOOKS:
            atexit.register(_release_python_states)
        _EXIT_HOOKS[lib] = fn


def _release_python_states() -> None:
    for fn in _EXIT_HOOKS.values():
        fn()


def _balance_failed_call(slave) -> None:
    """One more reference to what the wrapper releases when a call raises: the instance,
    its class and its log queue (only for an instance the wrapper created)."""
    if slave.__dict__.get("_pcosim_native"):
        for obj in (slave, type(slave), slave.__dict__.get("log_queue")):
            if obj is not None:
                _incref(obj)


# --- variable tables ------------------------------------------------------------------------------

_TYPES = {float: Real, int: Integer, bool: Boolean, str: String}
_CAUS = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
         "output": Fmi2Causality.output, "local": Fmi2Causality.local}
_VAR = {"fixed": Fmi2Variability.fixed, "tunable": Fmi2Variability.tunable,
        "continuous": Fmi2Variability.continuous, "discrete": Fmi2Variability.discrete}

#: largest magnitude of a Real input a step accepts, in the input's unit (m, N): far beyond
#: the physics, small enough that nothing overflows
INPUT_LIMIT = 1e6

#: The most pantographs a catenary FMU takes: the number of its contact-point ports.
MAX_PANTOGRAPHS = 8


def _catenary_interface():
    rows = []
    for kind, name, unit, what in (
            ("input", "F_contact", "N", "contact force of pantograph {i}{role}, > 0 pushes the wire up"),
            ("output", "z_wire", "m", "contact-wire height at point {i}{role}"),
            ("output", "x", "m", "position of contact point {i}"),
            ("output", "w", "m", "wire displacement at point {i} from its initial height")):
        for i in range(1, MAX_PANTOGRAPHS + 1):
            role = " (leading)" if i == 1 else ""
            rows.append((f"{name}_{i}", kind, "continuous", unit, what.format(i=i, role=role), 0.0))
    return rows


#: The interface every catenary FMU shares (name, causality, variability, unit, description,
#: start): ports 1..MAX_PANTOGRAPHS; pantograph 1 leads, pantograph n_pantographs trails, and
#: the ports beyond n_pantographs repeat the trailing point (their inputs act nowhere).
CATENARY_INTERFACE = _catenary_interface()

#: The names of the per-point outputs of each port: z_wire_i, x_i, w_i.
CATENARY_POINT_OUTPUTS = tuple(f"{name}_{i}" for name in ("z_wire", "x", "w") for i in range(1, MAX_PANTOGRAPHS + 1))


def _catenary_derivatives():
    from pcosim_base.stepping import step_derivative_name
    ports = range(1, MAX_PANTOGRAPHS + 1)
    return [(step_derivative_name(f"z_wire_{i}", f"F_contact_{j}"), i - 1, j - 1) for i in ports for j in ports]


#: The step derivatives every catenary FMU gives: (output name, point i - 1, force j - 1) for
#: d z_wire_i / d F_contact_j over the last step (the compliance between the contact points).
CATENARY_DERIVATIVES = _catenary_derivatives()


def step_derivative_rows(entries, unit: str, what) -> list:
    """Variable-table rows of step-derivative outputs ``entries`` ((name, i, j), ...);
    ``what(i, j)`` describes one."""
    return [(name, "output", "continuous", unit, f"{what(i, j)}, over the last step (its end value's "
             f"effect; the state at its start fixed)", 0.0) for name, i, j in entries]


def add_step_derivatives(cls, entries, jacobian) -> None:
    """Make the outputs ``entries`` ((name, i, j), ...) of FMU class ``cls`` read element
    (i, j) of ``jacobian(slave)`` (the model's :meth:`step_jacobian`, 0 where it has no such
    element), computed when read and not part of the saved state (derived from it)."""
    def prop(i, j):
        def get(self):
            J = jacobian(self) if self.model is not None else None
            return float(J[i][j]) if J is not None and i < len(J) and j < len(J[i]) else 0.0
        return property(get, lambda self, value: None)
    for name, i, j in entries:
        setattr(cls, _attr(name), prop(i, j))
    cls.STATE_SKIP = tuple(getattr(cls, "STATE_SKIP", ())) + tuple(name for name, _, _ in entries)
    cls.DEPENDENCIES = {**cls.DEPENDENCIES, **{name: [] for name, _, _ in entries}}


def catenary_derivative_rows() -> list:
    """The rows of :data:`CATENARY_DERIVATIVES` (both catenary FMUs)."""
    return step_derivative_rows(CATENARY_DERIVATIVES, "m/N", lambda i, j: (
        f"d z_wire_{i + 1} / d F_contact_{j + 1}: the wire's compliance at contact point {i + 1} to the force "
        f"at point {j + 1}"))


def catenary_jacobian(slave):
    """The model's step derivatives as the catenary FMUs' outputs index them (ports
    1..MAX_PANTOGRAPHS; the ports beyond the model's N points repeat its trailing point, and
    their forces act nowhere)."""
    import numpy as np
    J = slave.model.step_jacobian()
    n = J.shape[0]
    if n == MAX_PANTOGRAPHS:
        return J
    out = np.zeros((MAX_PANTOGRAPHS, MAX_PANTOGRAPHS))
    out[:n, :n] = J
    out[n:, :n] = J[n - 1]
    return out


def contact_parameters(x_start: float, start_state: str) -> list:
    """The parameters of the moving contact points every catenary FMU has: speed, number of
    pantographs, separation or offsets (``catenary_model.contacts``), start position
    ``x_start`` [m] and the force the line starts in equilibrium with (``start_state``: which
    equilibrium, e.g. "steady" or "static")."""
    from pantograph_model import SEED_UPLIFT
    return [
        ("speed", "parameter", "fixed", "m/s", "train speed", 300.0 / 3.6),
        ("n_pantographs", "parameter", "fixed", "", f"number of pantographs, 1 to {MAX_PANTOGRAPHS}", 1),
        ("L", "parameter", "fixed", "m", "separation of the pantographs (two or more, equally spaced, when "
                                         "'offsets' is empty)", 200.0),
        ("offsets", "parameter", "fixed", "", "distances [m] of pantographs 1..n_pantographs ahead of the trailing "
                                              "one, comma-separated, decreasing, the last 0 (empty: spacings of L)", ""),
        ("x_start", "parameter", "fixed", "m", "position of the trailing (or only) pantograph at t = 0", x_start),
        ("F_mean", "parameter", "fixed", "N", f"contact force the line is in {start_state} equilibrium with at t = 0",
         SEED_UPLIFT),
    ]


def contact_offsets_of(slave) -> tuple:
    """The FMU's contact-point offsets from its parameters n_pantographs, L and offsets, or a
    ValueError naming the parameter and its valid range."""
    from catenary_model.contacts import contact_offsets
    if not 1 <= slave.n_pantographs <= MAX_PANTOGRAPHS:
        raise ValueError(f"parameter 'n_pantographs' must be in [1, {MAX_PANTOGRAPHS}] (got {slave.n_pantographs})")
    return contact_offsets(slave.n_pantographs, slave.L, slave.offsets)


def write_points(slave, x, w, z) -> None:
    """Set the per-point outputs x_i, w_i, z_wire_i of ports 1..MAX_PANTOGRAPHS from the N
    points' values (sequences); the ports beyond N repeat point N."""
    n = len(x)
    for i in range(MAX_PANTOGRAPHS):
        k = i if i < n else n - 1
        setattr(slave, f"x_{i + 1}", x[k])
        setattr(slave, f"w_{i + 1}", w[k])
        setattr(slave, f"z_wire_{i + 1}", z[k])


def contact_inputs(slave, n: int) -> tuple:
    """The contact forces F_contact_1..n of the FMU's N points."""
    return tuple(getattr(slave, f"F_contact_{i + 1}") for i in range(n))


def hold_mode(input_interpolation: int) -> str:
    """FMU parameter ``input_interpolation`` (0, 1, 2) -> the models' hold mode."""
    modes = {0: "zoh", 1: "foh", 2: "quadratic"}
    if input_interpolation not in modes:
        raise ValueError(f"parameter 'input_interpolation' must be 0, 1 or 2 (got {input_interpolation})")
    return modes[input_interpolation]


def _attr(name: str) -> str:
    """Python attribute behind an FMI name: 'm[1]' -> 'm_1'."""
    return name.replace("[", "_").replace("]", "").replace(".", "_")


#: FMI states (Reference FMUs' names) in which each kind of variable may be set
_SETTABLE_IN = {
    ("input", None): ("instantiated", "initialization", "stepping"),
    ("parameter", "fixed"): ("instantiated", "initialization"),
    ("parameter", "tunable"): ("instantiated", "initialization", "stepping"),
}
_STATES = ("instantiated", "initialization", "stepping", "terminated", "error")


def _index_variables(slave, table) -> None:
    """Value-reference tables: Real attributes (``_real_attr``), each variable's name, type,
    causality and variability (``_var_info``), the Reals settable in each FMI state
    (``_settable``) and the Real inputs a step checks (``_checked_inputs``)."""
    units = {row[0]: row[3] for row in table}
    attr, info = {}, {}
    settable = {s: {} for s in _STATES}
    checked = []
    for vr, v in slave.vars.items():
        kind = type(v).__name__
        caus = v.causality.name
        var = v.variability.name
        info[vr] = (v.name, kind, caus, var)
        if isinstance(v, Real):
            attr[vr] = _attr(v.name)
            for s in _SETTABLE_IN.get((caus, None if caus == "input" else var), ()):
                settable[s][vr] = attr[vr]
            if caus == "input":
                checked.append((v.name, attr[vr], units.get(v.name, "")))
    slave._real_attr, slave._var_info, slave._settable = attr, info, settable
    slave._checked_inputs = tuple(checked)
    slave._settable_now = settable[slave.__dict__.get("_fmi_state", "instantiated")]


def fast_real_io(slave) -> None:
    """Real values by value reference straight from the attributes (pythonfmu's generic
    get_real/set_real check every variable's type on every call)."""
    _index_variables(slave, getattr(slave, "TABLE", ()))


def get_reals(slave, vrs):
    try:
        return [getattr(slave, slave._real_attr[vr]) for vr in vrs]
    except KeyError:
        raise TypeError(f"a value reference in {list(vrs)} is not of type Real") from None


def set_reals(slave, vrs, values):
    """Set Reals by value reference, all or none: each must be settable in the instance's
    FMI state (an input; a parameter before initialisation ends, or a tunable one)."""
    allowed = slave._settable_now
    try:
        attrs = [allowed[vr] for vr in vrs]
    except KeyError:
        bad = next(vr for vr in vrs if vr not in allowed)
        raise _Refused(slave, "fmi2SetReal", _not_settable(slave, bad, "Real")) from None
    for a, x in zip(attrs, values):
        setattr(slave, a, x)


def _not_settable(slave, vr, kind: str) -> str:
    """Why the variable ``vr`` cannot be set as a ``kind`` now."""
    info = slave._var_info.get(vr)
    if info is None:
        return f"value reference {vr} is not a variable of this FMU"
    name, vkind, caus, var = info
    if vkind != kind:
        return f"'{name}' (value reference {vr}) is {_article(vkind)} {vkind}, not {_article(kind)} {kind}"
    state = slave.__dict__.get("_fmi_state", "instantiated")
    if caus not in ("input", "parameter"):
        return f"'{name}' is {_article(caus)} {caus}: only inputs and parameters can be set"
    if state in ("terminated", "error"):
        return f"'{name}' cannot be set: {_WHERE[state](slave)}"
    return f"parameter '{name}' is fixed: it can be set only before fmi2ExitInitializationMode"


def _article(word: str) -> str:
    return "an" if word[0] in "aeiouAEIOU" else "a"


def register_table(slave, table) -> None:
    """Register every row of ``table`` on ``slave`` as an attribute-backed variable."""
    for name, caus, var, unit, desc, start in table:
        kind = _TYPES[type(start)]
        attr = _attr(name)
        setattr(slave, attr, start)
        if kind is Real and var in ("continuous",) and caus in ("input", "output"):
            variability = Fmi2Variability.continuous
        else:
            variability = _VAR[var]
        slave.register_variable(kind(name, causality=_CAUS[caus], variability=variability,
                                     description=desc,
                                     getter=(lambda a=attr: getattr(slave, a)),
                                     setter=None if caus == "output" else (lambda x, a=attr: setattr(slave, a, x))))
    _index_variables(slave, table)


def _state_names(table, skip=()) -> list[str]:
    """Attributes that change after initialisation: inputs and outputs (parameters are fixed),
    less those in ``skip`` (outputs derived from the model's state when read)."""
    return [_attr(row[0]) for row in table if row[1] in ("input", "output", "local") and row[0] not in skip]


def snapshot(slave, table, model) -> dict:
    """The inputs, outputs and the model's whole internal state (values are immutable scalars)."""
    names = slave.__dict__.get("_pcosim_state_names")
    if names is None:
        names = slave._pcosim_state_names = _state_names(table, getattr(slave, "STATE_SKIP", ()))
    return {"values": {k: getattr(slave, k) for k in names},
            "model": None if model is None else model.get_state(),
            "extra": dict(getattr(slave, "_extra_state", {}))}  # flat dict of scalars


def restore(slave, state: dict, model) -> None:
    for k, v in state["values"].items():
        setattr(slave, k, v)
    if model is not None and state["model"] is not None:
        model.set_state(state["model"])
    slave._extra_state = dict(state["extra"])


# --- the FMI call rules ---------------------------------------------------------------------------

class _Refused(Exception):
    """A call the FMU refuses; the reason is logged (status error) when it is raised."""

    def __init__(self, slave, call: str, reason: str):
        super().__init__(reason)
        slave.log(f"{call} refused: {reason}", Fmi2Status.error)


_WHERE = {
    "instantiated": lambda s: "the instance is not initialised yet (fmi2EnterInitializationMode, then "
                              "fmi2ExitInitializationMode)",
    "initialization": lambda s: "the instance is in initialisation mode (fmi2ExitInitializationMode first)",
    "stepping": lambda s: "the instance is initialised already",
    "terminated": lambda s: "the instance is terminated",
    "error": lambda s: (f"the instance failed ({s.__dict__.get('_fmi_failure', 'see above')}): restore a saved "
                        "FMU state (fmi2SetFMUstate), reset or free it"),
}


def _set_state(slave, state: str) -> None:
    slave._fmi_state = state
    settable = slave.__dict__.get("_settable")
    if settable is not None:
        slave._settable_now = settable[state]


def _fail(slave, reason: str) -> None:
    """The instance cannot go on: further steps are refused until a state is restored."""
    slave._fmi_failure = reason
    _set_state(slave, "error")


def _require(slave, call: str, *states: str) -> None:
    state = slave.__dict__.get("_fmi_state", "instantiated")
    if state not in states:
        raise _Refused(slave, call, _WHERE[state](slave))


def _bad_input(slave):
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
    _require(slave, "fmi2SetupExperiment", "instantiated")
    if not math.isfinite(start_time):
        raise _Refused(slave, "fmi2SetupExperiment", f"the start time must be finite (got {start_time!r})")
    fn(slave, start_time, stop_time, tolerance)
    slave._fmi_next_t = float(start_time)


def _enter_initialization_mode(slave, fn):
    _require(slave, "fmi2EnterInitializationMode", "instantiated")
    fn(slave)
    _set_state(slave, "initialization")


def _exit_initialization_mode(slave, fn):
    _require(slave, "fmi2ExitInitializationMode", "initialization")
    bad = _bad_input(slave)
    if bad is not None:
        _fail(slave, f"{bad} when initialisation ended")
        raise _Refused(slave, "fmi2ExitInitializationMode", bad)
    since = len(slave.log_queue)
    try:
        fn(slave)
    except BaseException as exc:
        why = _describe(exc) if isinstance(exc, ValueError) else f"fmi2ExitInitializationMode failed: {_describe(exc)}"
        _fail(slave, why)
        if not _logged_error(slave, since):
            slave.log(why, Fmi2Status.error)
        raise
    _set_state(slave, "stepping")
    slave._fmi_h0 = None


def _refuse_step(slave, reason: str) -> bool:
    slave.log(f"fmi2DoStep refused: {reason}", Fmi2Status.error)
    return False


def _do_step(slave, fn, current_time, step_size):
    d = slave.__dict__
    state = d.get("_fmi_state", "instantiated")
    if state != "stepping":
        return _refuse_step(slave, _WHERE[state](slave))
    if not (math.isfinite(step_size) and step_size > 0.0):
        return _refuse_step(slave, f"the communication step size must be finite and > 0 s (got {step_size!r})")
    h0 = d.get("_fmi_h0")
    expected = d.get("_fmi_next_t")
    if not math.isfinite(current_time) or (
            expected is not None and abs(current_time - expected) > 1e-9 * max(1.0, abs(expected))):
        after = "the start time" if d.get("_fmi_h0") is None else "the end of the last step"
        return _refuse_step(slave, f"the communication point t = {current_time!r} s does not continue from "
                                   f"{after}, t = {expected!r} s")
    bad = _bad_input(slave)
    if bad is not None:
        return _refuse_step(slave, f"{bad} at t = {current_time:.6g} s")
    since = len(slave.log_queue)
    try:
        done = fn(slave, current_time, step_size)
    except BaseException as exc:  # the model stopped part-way: its state is not trusted any more
        reason = f"the step from t = {current_time:.6g} s failed: {_describe(exc)}"
        if not _logged_error(slave, since):
            slave.log(f"fmi2DoStep failed: {reason}", Fmi2Status.error)
        _fail(slave, reason)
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
    _set_state(slave, "terminated")


def _setter(call: str, kind: str):
    def set_values(slave, fn, vrs, values):
        allowed = slave._settable_now if kind == "Real" else None
        for vr in vrs:
            info = slave._var_info.get(vr)
            ok = (vr in allowed) if allowed is not None else (
                info is not None and info[1] == kind and slave.__dict__.get("_fmi_state", "instantiated") in
                _SETTABLE_IN.get((info[2], None if info[2] == "input" else info[3]), ()))
            if not ok:
                raise _Refused(slave, call, _not_settable(slave, vr, kind))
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
        raise _Refused(slave, "fmi2SetFMUstate", why or "this is not an FMU state of this FMU")
    if fmi["owner"] != slave.__dict__.get("_pcosim_token"):
        raise _Refused(slave, "fmi2SetFMUstate", "the FMU state was saved from another instance")
    since = len(slave.log_queue)
    try:
        fn(slave, state)
    except BaseException as exc:
        _fail(slave, f"fmi2SetFMUstate failed: {_describe(exc)}")
        if not _logged_error(slave, since):
            slave.log(f"fmi2SetFMUstate failed: {_describe(exc)}", Fmi2Status.error)
        raise
    _set_state(slave, fmi["state"])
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
            if not isinstance(exc, _Refused) and not _logged_error(self, since):
                self.log(f"{fmi_name} failed: {_describe(exc)}", Fmi2Status.error)
            _balance_failed_call(self)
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
            _guard_library_exit(os.path.abspath(self.resources))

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
                value = getattr(self, _attr(name))
                if not math.isfinite(value):
                    raise ValueError(f"parameter '{name}' must be a finite number (got {value})")


_guard_entry_points(StateAndRealIO)


# --- a lumped pantograph of any number of masses --------------------------------------------------

from pythonfmu import Fmi2Slave  # noqa: E402


def _pantograph_derivatives():
    from pcosim_base.stepping import step_derivative_name
    return [(step_derivative_name(out, "z_wire"), i, 0) for i, out in enumerate(("F_contact", "z_head"))]


_PANTOGRAPH_DERIVATIVES = _pantograph_derivatives()


class LumpedPantographSlave(StateAndRealIO, Fmi2Slave):
    """Base of the lumped-pantograph FMUs: input ``z_wire``; outputs ``F_contact``, ``z_head``.

    A subclass sets ``PARAMETERS`` (a ``pantograph_model.PantographParameters``: the start
    values); its variables ``m[i]``, ``c[i]``, ``k[i]``, ``k_h``, ``F_static`` are FMU parameters.
    """

    PARAMETERS = None
    TABLE: list = []
    DEPENDENCIES = {"F_contact": ["z_wire"], "z_head": []}

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        d = cls.PARAMETERS.to_dict()
        n = len(d["m"])
        rows = [
            ("z_wire", "input", "continuous", "m", "contact-wire height at the head", 5.3),
            ("F_contact", "output", "continuous", "N", "contact force, > 0 pushes the head down", 0.0),
            ("z_head", "output", "continuous", "m", "height of the head (top of the penalty spring)", 0.0),
        ]
        for i in range(n):
            rows.append((f"m[{i + 1}]", "parameter", "fixed", "kg", f"mass {i + 1} (1 = head)", float(d["m"][i])))
        for i in range(n):
            below = "the roof" if i == n - 1 else f"mass {i + 2}"
            rows.append((f"c[{i + 1}]", "parameter", "fixed", "N.s/m", f"damper from mass {i + 1} to {below}",
                         float(d["c"][i])))
        for i in range(n):
            below = "the roof" if i == n - 1 else f"mass {i + 2}"
            rows.append((f"k[{i + 1}]", "parameter", "fixed", "N/m", f"spring from mass {i + 1} to {below}",
                         float(d["k"][i])))
        rows += [
            ("k_h", "parameter", "fixed", "N/m", "penalty contact stiffness", float(d["k_h"])),
            ("F_static", "parameter", "fixed", "N", "static uplift on the lowest mass (the mean contact force)",
             float(d["F_static"])),
            ("input_interpolation", "parameter", "fixed", "",
             "0: z_wire is held over a step (FMI default); 1: it is the value at the end of the step "
             "and ramps from the previous one; 2: the parabola through it and the two previous", 0),
        ]
        rows += step_derivative_rows(_PANTOGRAPH_DERIVATIVES[:1], "N/m",
                                     lambda i, j: "d F_contact / d z_wire: the contact stiffness")
        rows += step_derivative_rows(_PANTOGRAPH_DERIVATIVES[1:], "1", lambda i, j: "d z_head / d z_wire")
        cls.TABLE = rows
        cls.N_MASSES = n
        add_step_derivatives(cls, _PANTOGRAPH_DERIVATIVES, lambda slave: slave.model.step_jacobian())

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        register_table(self, self.TABLE)
        self.model = None
        self._published_for = None

    def exit_initialization_mode(self):
        from pantograph_model import PantographDynamics, PantographParameters
        n = self.N_MASSES
        try:
            self.check_parameters()
            params = PantographParameters(
                m=tuple(getattr(self, f"m_{i + 1}") for i in range(n)),
                c=tuple(getattr(self, f"c_{i + 1}") for i in range(n)),
                k=tuple(getattr(self, f"k_{i + 1}") for i in range(n)),
                k_h=self.k_h, F_static=self.F_static, name=type(self).__name__)
            self.model = PantographDynamics(params, z_wire0=self.z_wire,
                                            hold=hold_mode(self.input_interpolation))
        except ValueError as exc:
            self.log(str(exc), Fmi2Status.error)
            raise
        self._publish()

    def _publish(self, out=None):
        F, zh = (self.model.outputs() if out is None else out).tolist()
        self.F_contact, self.z_head = F, zh
        self._published_for = self.z_wire

    def do_step(self, current_time, step_size):
        try:
            self.model.set_inputs((self.z_wire,))
            out = self.model.step(step_size)
        except Exception as exc:  # reported through the FMU logger; the step is discarded
            self.log(f"t = {current_time + step_size:.6g} s: {exc}", Fmi2Status.error)
            raise
        self._publish(out)
        return True

    def get_real(self, vrs):
        # F_contact follows z_wire at once (penalty spring): refresh if z_wire was set since,
        # unless z_wire is one a step would refuse (the outputs then stay as they were)
        if self.model is not None and self.z_wire != self._published_for and _bad_input(self) is None:
            self.model.set_inputs((self.z_wire,))
            self._publish()
        return get_reals(self, vrs)
