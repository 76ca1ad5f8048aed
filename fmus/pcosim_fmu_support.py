"""Shared helpers bundled into every pcosim FMU (pythonfmu) - variable tables and state.

Each FMU class declares ``TABLE``: rows of (name, causality, variability, unit, description,
start), and ``DEPENDENCIES``: for each output the inputs it depends on directly. The build
reads both to write units and the model structure into modelDescription.xml (pythonfmu
writes neither).
"""
from __future__ import annotations

import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

__all__ = ["register_table", "Fmi2Status", "snapshot", "restore", "LumpedPantographSlave",
           "pin_globals", "hold_mode", "get_reals", "set_reals", "CATENARY_INTERFACE", "contact_parameters",
           "StateAndRealIO"]

_PINS: list = []


def pin_globals(module_globals: dict) -> None:
    """Keep a reference to an FMU script's module dict.

    pythonfmu's loader (``findClass`` in its C++ wrapper, 0.7.x) executes the script against
    the module's dict and then releases that dict once more than it acquired it, on every
    instantiation. A script that calls this function at its end adds one reference each
    time it is executed, which balances the extra release; without it the dict is freed
    after a few instances and the host crashes or cannot find the FMU class.
    """
    _PINS.append(module_globals)

_TYPES = {float: Real, int: Integer, bool: Boolean, str: String}
_CAUS = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
         "output": Fmi2Causality.output, "local": Fmi2Causality.local}
_VAR = {"fixed": Fmi2Variability.fixed, "tunable": Fmi2Variability.tunable,
        "continuous": Fmi2Variability.continuous, "discrete": Fmi2Variability.discrete}


#: The interface every catenary FMU shares (name, causality, variability, unit, description, start).
CATENARY_INTERFACE = [
    ("F_contact_1", "input", "continuous", "N", "contact force of pantograph 1 (leading), > 0 pushes the wire up", 0.0),
    ("F_contact_2", "input", "continuous", "N", "contact force of pantograph 2 (trailing)", 0.0),
    ("z_wire_1", "output", "continuous", "m", "contact-wire height at point 1", 0.0),
    ("z_wire_2", "output", "continuous", "m", "contact-wire height at point 2", 0.0),
    ("x_1", "output", "continuous", "m", "position of contact point 1", 0.0),
    ("x_2", "output", "continuous", "m", "position of contact point 2", 0.0),
    ("w_1", "output", "continuous", "m", "wire displacement at point 1 from its initial height", 0.0),
    ("w_2", "output", "continuous", "m", "wire displacement at point 2 from its initial height", 0.0),
]


def contact_parameters(x_start: float, start_state: str) -> list:
    """The parameters of the moving contact points every catenary FMU has: speed, number of
    pantographs, separation, start position ``x_start`` [m] and the force the line starts in
    equilibrium with (``start_state``: which equilibrium, e.g. "steady" or "static")."""
    from pantograph_model import SEED_UPLIFT
    return [
        ("speed", "parameter", "fixed", "m/s", "train speed", 300.0 / 3.6),
        ("n_pantographs", "parameter", "fixed", "", "number of pantographs (1 or 2)", 1),
        ("L", "parameter", "fixed", "m", "separation of the pantographs (two pantographs)", 200.0),
        ("x_start", "parameter", "fixed", "m", "position of the trailing (or only) pantograph at t = 0", x_start),
        ("F_mean", "parameter", "fixed", "N", f"contact force the line is in {start_state} equilibrium with at t = 0",
         SEED_UPLIFT),
    ]


def hold_mode(input_interpolation: int) -> str:
    """FMU parameter ``input_interpolation`` (0, 1, 2) -> the models' hold mode."""
    modes = {0: "zoh", 1: "foh", 2: "quadratic"}
    if input_interpolation not in modes:
        raise ValueError(f"parameter 'input_interpolation' must be 0, 1 or 2 (got {input_interpolation})")
    return modes[input_interpolation]


def _attr(name: str) -> str:
    """Python attribute behind an FMI name: 'm[1]' -> 'm_1'."""
    return name.replace("[", "_").replace("]", "").replace(".", "_")


def fast_real_io(slave) -> None:
    """Real values by value reference straight from the attributes (pythonfmu's generic
    get_real/set_real check every variable's type on every call)."""
    attr = {}
    for vr, v in slave.vars.items():
        if isinstance(v, Real):
            attr[vr] = _attr(v.name)
    slave._real_attr = attr


def get_reals(slave, vrs):
    try:
        return [getattr(slave, slave._real_attr[vr]) for vr in vrs]
    except KeyError:
        raise TypeError(f"a value reference in {list(vrs)} is not of type Real") from None


def set_reals(slave, vrs, values):
    try:
        for vr, x in zip(vrs, values):
            setattr(slave, slave._real_attr[vr], x)
    except KeyError:
        raise TypeError(f"a value reference in {list(vrs)} is not of type Real") from None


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
    fast_real_io(slave)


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


class StateAndRealIO:
    """Mixin for the pcosim FMU classes: Real I/O by value reference, and fmi2Get/SetFMUstate
    covering the inputs, outputs and the model's whole internal state (``self.model``)."""

    def get_real(self, vrs):
        return get_reals(self, vrs)

    def set_real(self, vrs, values):
        set_reals(self, vrs, values)

    def _get_fmu_state(self):
        return snapshot(self, self.TABLE, self.model)

    def _set_fmu_state(self, state):
        restore(self, state, self.model)

    def check_parameters(self) -> None:
        """Every Real parameter finite, else ValueError naming it (what the FMU logs)."""
        for name, caus, _, _, _, start in self.TABLE:
            if caus == "parameter" and isinstance(start, float):
                value = getattr(self, _attr(name))
                if not math.isfinite(value):
                    raise ValueError(f"parameter '{name}' must be a finite number (got {value})")


# --- a lumped pantograph of any number of masses --------------------------------------------------

from pythonfmu import Fmi2Slave  # noqa: E402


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
            below = "the roof" if i == n - 1 else f"mass {i + 2}"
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
        cls.TABLE = rows
        cls.N_MASSES = n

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
        except Exception as exc:  # reported through the FMU logger, then fmi2Error
            self.log(f"t = {current_time + step_size:.6g} s: {exc}", Fmi2Status.error)
            raise
        self._publish(out)
        return True

    def get_real(self, vrs):
        # F_contact follows z_wire at once (penalty spring): refresh if z_wire was set since
        if self.model is not None and self.z_wire != self._published_for:
            self.model.set_inputs((self.z_wire,))
            self._publish()
        return get_reals(self, vrs)
