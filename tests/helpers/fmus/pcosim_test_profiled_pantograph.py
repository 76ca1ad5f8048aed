"""Test-only FMU: the 3-mass pantograph running on a wire of initial height z0(x).

It adds z0(x_contact) = sum A_n cos(2 pi n x / span_length + phi_n) to the wire height it is
given ('n:A_mm[:phi_deg],...' in z0_harmonics), so a flat catenary coupled to it is, for the
pantograph and the contact force, that catenary with z0 as its initial height."""
import math
from dataclasses import replace

from pantograph_model import SEED_PANTOGRAPH, SEED_UPLIFT
from pcosim_fmus.call_rules import Fmi2Status
from pcosim_fmus.wrapper import pin_globals
from pcosim_fmus.lumped import LumpedPantographSlave
from pcosim_fmus.variables import get_reals, hold_mode


class ProfiledPantograph3Mass(LumpedPantographSlave):
    author = "pcosim tests"
    description = "3-mass pantograph seeing z_wire + z0(x_contact)"
    PARAMETERS = replace(SEED_PANTOGRAPH, F_static=SEED_UPLIFT)
    DEPENDENCIES = {"F_contact": ["z_wire", "x_contact"], "z_head": []}

    def _height(self):
        z = self.z_wire
        for n, a, ph in self._harm:
            z += a * math.cos(2 * math.pi * n * self.x_contact / self.span_length + ph)
        return z

    def exit_initialization_mode(self):
        from pantograph_model import PantographDynamics, PantographParameters
        self._harm = []
        for item in filter(None, (s.strip() for s in self.z0_harmonics.split(","))):
            p = item.split(":")
            self._harm.append((int(p[0]), float(p[1]) * 1e-3, math.radians(float(p[2]) if len(p) > 2 else 0.0)))
        n = self.N_MASSES
        params = PantographParameters(m=tuple(getattr(self, f"m_{i + 1}") for i in range(n)),
                                      c=tuple(getattr(self, f"c_{i + 1}") for i in range(n)),
                                      k=tuple(getattr(self, f"k_{i + 1}") for i in range(n)),
                                      k_h=self.k_h, F_static=self.F_static, name="profiled")
        self.model = PantographDynamics(params, z_wire0=self._height(), hold=hold_mode(self.input_interpolation))
        self._publish()

    def _publish(self, out=None):
        F, zh = (self.model.outputs() if out is None else out).tolist()
        self.F_contact, self.z_head = F, zh
        self._published_for = (self.z_wire, self.x_contact)

    def do_step(self, current_time, step_size):
        try:
            self.model.set_inputs((self._height(),))
            out = self.model.step(step_size)
        except Exception as exc:
            self.log(f"t = {current_time + step_size:.6g} s: {exc}", Fmi2Status.error)
            raise
        self._publish(out)
        return True

    def get_real(self, vrs):
        if self.model is not None and (self.z_wire, self.x_contact) != self._published_for:
            self.model.set_inputs((self._height(),))
            self._publish()
        return get_reals(self, vrs)


ProfiledPantograph3Mass.TABLE = ProfiledPantograph3Mass.TABLE + [
    ("x_contact", "input", "continuous", "m", "position of the contact point", 0.0),
    ("z0_harmonics", "parameter", "fixed", "", "z0 as 'n:amplitude_mm[:phase_deg],...'", ""),
    ("span_length", "parameter", "fixed", "m", "period of z0", 65.0),
]

pin_globals(globals())
