"""The base class of the lumped-pantograph FMUs: a chain of any number of masses in penalty
contact (``pantograph_model.PantographDynamics``)."""
from __future__ import annotations

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from pcosim_base.stepping import step_derivative_name

from .call_rules import StateAndRealIO, bad_input
from .variables import add_step_derivatives, get_reals, hold_mode, register_table, step_derivative_rows

__all__ = ["LumpedPantographSlave", "lumped_class"]

def _pantograph_derivatives():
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
        # the contact stiffness is that of the regime the wire height set makes (0 out of contact)
        add_step_derivatives(cls, _PANTOGRAPH_DERIVATIVES, lambda slave: slave.model.step_jacobian(),
                             {_PANTOGRAPH_DERIVATIVES[0][0]: ["z_wire"]})

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        register_table(self, self.TABLE)
        self.model = None
        self._published_for = None

    def _parameters(self):
        """The pantograph's parameters as set now, checked (ValueError naming a bad one)."""
        from pantograph_model import PantographParameters
        n = self.N_MASSES
        self.check_parameters()
        return PantographParameters(m=tuple(getattr(self, f"m_{i + 1}") for i in range(n)),
                                    c=tuple(getattr(self, f"c_{i + 1}") for i in range(n)),
                                    k=tuple(getattr(self, f"k_{i + 1}") for i in range(n)),
                                    k_h=self.k_h, F_static=self.F_static, name=type(self).__name__)

    def export_data(self) -> dict:
        """What a native export of this FMU needs, for the parameters set now: the number of
        masses ``n_masses``, the checked ``parameters`` and the largest static uplift
        ``max_static_uplift`` [N]. A bad parameter raises ValueError naming it."""
        from pantograph_model import MAX_STATIC_UPLIFT
        params = self._parameters()
        hold_mode(self.input_interpolation)
        return {"n_masses": self.N_MASSES, "parameters": params, "max_static_uplift": MAX_STATIC_UPLIFT}

    def exit_initialization_mode(self):
        from pantograph_model import PantographDynamics
        try:
            params = self._parameters()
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
        if self.model is not None and self.z_wire != self._published_for and bad_input(self) is None:
            self.model.set_inputs((self.z_wire,))
            self._publish()
        return get_reals(self, vrs)


def lumped_class(identifier: str, pantograph_file) -> type:
    """A lumped-pantograph FMU class named ``identifier`` for the chain of a pantograph TOML
    file (its ``[pantograph]`` table, whose values become the start values)."""
    from pantograph_model import PantographParameters
    params = PantographParameters.from_toml(pantograph_file)
    return type(identifier, (LumpedPantographSlave,), {
        "PARAMETERS": params, "author": "pcosim",
        "description": f"{params.name}: {params.n_masses}-mass pantograph, penalty contact with loss of contact"})
