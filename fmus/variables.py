"""Variable tables and Real I/O of the pcosim FMU classes.

Each FMU class declares ``TABLE``: rows of (name, causality, variability, unit, description,
start), and ``DEPENDENCIES``: for each output the inputs it depends on directly. The build
reads both to write units and the model structure into modelDescription.xml (pythonfmu
writes neither). This module registers a table's variables on an instance, indexes them by
value reference for fast Real I/O, snapshots and restores their values with the model's
state, and adds the step-derivative outputs.
"""
from __future__ import annotations

from pythonfmu import Boolean, Fmi2Causality, Fmi2Variability, Integer, Real, String

from .states import SETTABLE_IN, STATES, WHERE, Refused

__all__ = ["INPUT_LIMIT", "attribute_name", "register_table", "fast_real_io", "get_reals", "set_reals",
           "not_settable", "snapshot", "restore", "step_derivative_rows", "add_step_derivatives", "hold_mode"]

_TYPES = {float: Real, int: Integer, bool: Boolean, str: String}
_CAUS = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
         "output": Fmi2Causality.output, "local": Fmi2Causality.local}
_VAR = {"fixed": Fmi2Variability.fixed, "tunable": Fmi2Variability.tunable,
        "continuous": Fmi2Variability.continuous, "discrete": Fmi2Variability.discrete}

#: largest magnitude of a Real input a step accepts, in the input's unit (m, N): far beyond
#: the physics, small enough that nothing overflows
INPUT_LIMIT = 1e6


def step_derivative_rows(entries, unit: str, what) -> list:
    """Variable-table rows of step-derivative outputs ``entries`` ((name, i, j), ...);
    ``what(i, j)`` describes one."""
    return [(name, "output", "continuous", unit, f"{what(i, j)}, over the last step (its end value's "
             f"effect; the state at its start fixed)", 0.0) for name, i, j in entries]


def add_step_derivatives(cls, entries, jacobian, depends: dict | None = None) -> None:
    """Make the outputs ``entries`` ((name, i, j), ...) of FMU class ``cls`` read element
    (i, j) of ``jacobian(slave)`` (the model's :meth:`step_jacobian`, 0 where it has no such
    element), computed when read and not part of the saved state (derived from it).
    ``depends``: the inputs an entry depends on directly (as the contact stiffness on the wire
    height that makes or breaks contact), by name; none for the others."""
    def prop(i, j):
        def get(self):
            J = jacobian(self) if self.model is not None else None
            return float(J[i][j]) if J is not None and i < len(J) and j < len(J[i]) else 0.0
        return property(get, lambda self, value: None)
    for name, i, j in entries:
        setattr(cls, attribute_name(name), prop(i, j))
    cls.STATE_SKIP = tuple(getattr(cls, "STATE_SKIP", ())) + tuple(name for name, _, _ in entries)
    cls.DEPENDENCIES = {**cls.DEPENDENCIES, **{name: list((depends or {}).get(name, ())) for name, _, _ in entries}}



def hold_mode(input_interpolation: int) -> str:
    """FMU parameter ``input_interpolation`` (0, 1, 2) -> the models' hold mode."""
    modes = {0: "zoh", 1: "foh", 2: "quadratic"}
    if input_interpolation not in modes:
        raise ValueError(f"parameter 'input_interpolation' must be 0, 1 or 2 (got {input_interpolation})")
    return modes[input_interpolation]


def attribute_name(name: str) -> str:
    """Python attribute behind an FMI name: 'm[1]' -> 'm_1'."""
    return name.replace("[", "_").replace("]", "").replace(".", "_")



def _index_variables(slave, table) -> None:
    """Value-reference tables: Real attributes (``_real_attr``), each variable's name, type,
    causality and variability (``_var_info``), the Reals settable in each FMI state
    (``_settable``) and the Real inputs a step checks (``_checked_inputs``)."""
    units = {row[0]: row[3] for row in table}
    attr, info = {}, {}
    settable = {s: {} for s in STATES}
    checked = []
    for vr, v in slave.vars.items():
        kind = type(v).__name__
        caus = v.causality.name
        var = v.variability.name
        info[vr] = (v.name, kind, caus, var)
        if isinstance(v, Real):
            attr[vr] = attribute_name(v.name)
            for s in SETTABLE_IN.get((caus, None if caus == "input" else var), ()):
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
        raise Refused(slave, "fmi2SetReal", not_settable(slave, bad, "Real")) from None
    for a, x in zip(attrs, values):
        setattr(slave, a, x)


def not_settable(slave, vr, kind: str) -> str:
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
        return f"'{name}' cannot be set: {WHERE[state](slave)}"
    return f"parameter '{name}' is fixed: it can be set only before fmi2ExitInitializationMode"


def _article(word: str) -> str:
    return "an" if word[0] in "aeiouAEIOU" else "a"


def register_table(slave, table) -> None:
    """Register every row of ``table`` on ``slave`` as an attribute-backed variable."""
    for name, caus, var, unit, desc, start in table:
        kind = _TYPES[type(start)]
        attr = attribute_name(name)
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
    return [attribute_name(row[0]) for row in table if row[1] in ("input", "output", "local") and row[0] not in skip]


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
