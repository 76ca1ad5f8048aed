"""FMU `CatenaryFE`: the finite-element catenary for 1 to 8 moving pantographs (FMI 2.0 CS).

Same interface as `CatenaryASM2` (inputs ``F_contact_i``; outputs ``z_wire_i``, ``x_i``,
``w_i``, i = 1..n_pantographs, the offsets from ``n_pantographs``, ``L`` and ``offsets``) plus
``uplift_max``, the largest steady-arm uplift at the moment, ``uplift_i`` (at the steady arm
nearest each contact point: their maxima over a run are each pantograph's maximum uplift),
``dropper_force_min`` and ``n_slack_droppers``. The design is a preset (seed, en50318_2002) or a
design TOML file, with random dropper length errors if ``dropper_length_sd`` > 0 (drawn from
``dropper_seed``; they change the static configuration, ``catenary_model.fe.statics``); the
line starts in static equilibrium under ``F_mean`` at the contact points. The physics is
``catenary_model.fe.FEDynamics`` (HHT-alpha, slack droppers); this class registers variables
and delegates.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from pythonfmu import Fmi2Slave

from catenary_model.fe import DEFAULT_MESH_SIZE, MESH_SIZE_RANGE, PRESETS
from catenary_model.fe.design import MAX_DROPPER_LENGTH_SD
from pcosim_fmus.call_rules import Fmi2Status, StateAndRealIO
from pcosim_fmus.wrapper import pin_globals
from pcosim_fmus.variables import add_step_derivatives, hold_mode, register_table
from pcosim_fmus.catenary_ports import (CATENARY_DERIVATIVES, CATENARY_INTERFACE, CATENARY_POINT_OUTPUTS,
                                        MAX_PANTOGRAPHS, catenary_derivative_rows, catenary_jacobian, contact_inputs,
                                        contact_offsets_of, contact_parameters, write_points)

_DESIGNS_OWN = -1  # a tolerance parameter at this value takes the design's

_TABLE = CATENARY_INTERFACE + catenary_derivative_rows() + [
    ("uplift_max", "output", "continuous", "m", "largest uplift of the contact wire at a steady arm, now", 0.0),
] + [
    (f"uplift_{i}", "output", "continuous", "m", f"uplift of the steady arm nearest to contact point {i}, now", 0.0)
    for i in range(1, MAX_PANTOGRAPHS + 1)
] + [
    ("dropper_force_min", "output", "continuous", "N",
     "smallest force in a taut dropper, now (slack droppers carry none; never < 0)", 0.0),
    ("n_slack_droppers", "output", "continuous", "", "number of slack droppers, now", 0.0),
    ("design", "parameter", "fixed", "", f"design preset ({', '.join(PRESETS)}) or a design TOML file", "seed"),
] + contact_parameters(130.0, "static") + [
    ("mesh_size", "parameter", "fixed", "m",
     f"largest element length, in [{MESH_SIZE_RANGE[0]:g}, {MESH_SIZE_RANGE[1]:g}] m", DEFAULT_MESH_SIZE),
    ("input_interpolation", "parameter", "fixed", "",
     "0: forces are held over a step (FMI default); 1 or 2: they are the values at the end of the step", 0),
    ("dropper_length_sd", "parameter", "fixed", "m",
     f"standard deviation of the droppers' installation length errors (independent, normal), in "
     f"[0, {MAX_DROPPER_LENGTH_SD:g}] m; -1: the design's (none in the presets)", _DESIGNS_OWN + 0.0),
    ("dropper_seed", "parameter", "fixed", "",
     "seed of the droppers' length errors (the same seed, the same errors), >= 0; -1: the design's", _DESIGNS_OWN),
]
DERIVED = ("uplift_max",) + tuple(f"uplift_{i}" for i in range(1, MAX_PANTOGRAPHS + 1)) + (
    "dropper_force_min", "n_slack_droppers")
_DEPENDENCIES = {n: [] for n in CATENARY_POINT_OUTPUTS + DERIVED}


class CatenaryFE(StateAndRealIO, Fmi2Slave):
    TABLE = _TABLE
    DEPENDENCIES = _DEPENDENCIES
    # steps of any size: the model factorises its scheme once per step size
    author = "pcosim"
    description = ("finite-element catenary (tensioned beams, slack droppers, HHT-alpha) for 1 to 8 "
                   "moving pantographs")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        register_table(self, self.TABLE)
        self.model = None
        self.fe = None
        self._extra_state = {}
        self._derived_for = None

    def _design_source(self):
        """A preset's file in this instance's own resources (the package imported first, by
        whichever instance, may be another FMU's, whose folder its host may have removed),
        else the design file named."""
        from catenary_model.fe.design import DESIGN_DIR, PRESETS
        if self.design in PRESETS and self.resources:
            own = Path(self.resources) / DESIGN_DIR.relative_to(DESIGN_DIR.parents[2]) / f"{self.design}.toml"
            if own.is_file():
                return own
        return self.design

    def exit_initialization_mode(self):
        from catenary_model.fe import (RECOMMENDED_SPEED_RATIO, assemble, check_mesh_size, check_speed, load_design,
                                       speed_ratio, with_tolerances)
        try:
            self.check_parameters()
            self._contact_offsets = contact_offsets_of(self)
            if not self.speed >= 0:
                raise ValueError(f"parameter 'speed' must be >= 0 m/s (got {self.speed:g})")
            check_mesh_size(self.mesh_size, "parameter 'mesh_size'")
            design = with_tolerances(load_design(self._design_source()), *(
                None if v == _DESIGNS_OWN else v for v in (self.dropper_length_sd, self.dropper_seed)))
            self.fe = assemble(design, mesh_size=self.mesh_size)
            check_speed(self.fe, self.speed, "speed")
            self._hold = hold_mode(self.input_interpolation)
        except ValueError as exc:
            self.log(str(exc), Fmi2Status.error)
            raise
        ratio = speed_ratio(self.fe, self.speed)
        if ratio > RECOMMENDED_SPEED_RATIO:
            # (no percent sign: the host formats the message as a printf format)
            self.log(f"speed {self.speed:g} m/s is {ratio:.2f} of the contact wire's wave speed "
                     f"({self.speed / ratio:.1f} m/s); EN 50119 recommends at most {RECOMMENDED_SPEED_RATIO:g} of it",
                     Fmi2Status.warning)
        tol = design.tolerances
        errors = (f", dropper length errors of sd {tol.dropper_length_sd:g} m (seed {tol.dropper_seed})"
                  if tol.dropper_length_sd > 0 else "")
        self.log(f"design '{design.name}': {design.spans} spans, {self.fe.n_dof} dofs{errors}", Fmi2Status.ok)
        self._extra_state = {"t": 0.0}
        self._make(1e-3)  # factorised for 1 ms; for another step size when a step first has it
        self._write(self.model.positions(0.0), self.model.outputs())

    def _make(self, h):
        from catenary_model.fe import FEDynamics
        d = self._contact_offsets
        self.model = FEDynamics(self.fe, h=h, v=self.speed, x0=self.x_start, offsets=d,
                                initial_forces=[self.F_mean] * len(d), hold=self._hold)

    def _write(self, x, w):
        z = self.fe.config.contact_height(x)
        write_points(self, x.tolist(), w.tolist(), (z + w).tolist())

    def _derived(self) -> dict:
        """The monitoring outputs, computed when read (not at every retry of a step) for the
        model's current state."""
        m = self.model
        if m is None:
            return dict.fromkeys(DERIVED, 0.0)
        if self._derived_for is m.u:
            return self._derived_values
        uplift = m.support_uplift()
        x = m.positions(m.time)
        xs = self.fe.config.support_x
        near = [int(np.argmin(np.abs(xs - xi))) for xi in x]
        out = {"uplift_max": float(uplift.max()), "dropper_force_min": 0.0, "n_slack_droppers": 0.0}
        for i in range(MAX_PANTOGRAPHS):
            out[f"uplift_{i + 1}"] = float(uplift[near[min(i, len(near) - 1)]])
        if m.n_droppers:
            T = m.dropper_tension()
            taut = ~m.slack
            out["dropper_force_min"] = float(T[taut].min()) if taut.any() else 0.0
            out["n_slack_droppers"] = float(np.count_nonzero(m.slack))
        self._derived_for, self._derived_values = m.u, out
        return out

    def do_step(self, current_time, step_size):
        try:
            self.model.set_inputs(contact_inputs(self, len(self._contact_offsets)))
            w = self.model.step(step_size)
            self._extra_state["t"] = current_time + step_size
            self._write(self.model.positions(self.model.time), w)
        except Exception as exc:
            self.log(f"t = {current_time + step_size:.6g} s: {exc}", Fmi2Status.error)
            raise
        return True


def _derived_property(name):
    return property(lambda self: self._derived()[name], lambda self, value: None,
                    doc=f"output '{name}', computed when read")


for _name in DERIVED:
    setattr(CatenaryFE, _name, _derived_property(_name))
CatenaryFE.STATE_SKIP = DERIVED  # derived from the model's state: not saved with it

add_step_derivatives(CatenaryFE, CATENARY_DERIVATIVES, catenary_jacobian)
pin_globals(globals())  # work-arounds for pythonfmu's native wrapper (see pcosim_fmus.wrapper)
