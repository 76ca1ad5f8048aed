"""A pantograph FMU as a user outside pcosim writes one: plain pythonfmu, built with
`pythonfmu build`, no units, no state save/restore, nothing from pcosim.

Two masses (head m1 on m2, m2 on the roof), penalty contact k_h with the wire, the uplift
F_static on m2; integrated by classical Runge-Kutta in sub-steps of at most 0.1 ms with the
wire height held over the communication step. Deviations y1, y2 from the static state in
contact with the first wire height:

    m1 y1'' = -k1 (y1 - y2) - c1 (y1' - y2') - k_h (y1 - dz)
    m2 y2'' =  k1 (y1 - y2) + c1 (y1' - y2') - k2 y2 - c2 y2'
    F_contact = F_static + k_h (y1 - dz)   (dz: the wire's rise since the start; never < 0)

With `mm_and_up = True` (the variant for transformations) the wire height comes in mm and
the force goes out as the force on the pantograph, positive upwards (the opposite sign).
"""
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class ForeignPantograph(Fmi2Slave):
    author = "a user"
    description = "2-mass pantograph, RK4, no units"
    mm_and_up = False

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.z_wire = 5.3 * (1000.0 if self.mm_and_up else 1.0)
        self.F_contact = 0.0
        self.m1, self.m2, self.c1, self.c2, self.k1, self.k2 = 7.2, 15.0, 10.0, 90.0, 4200.0, 50.0
        self.k_h, self.F_static = 50000.0, 120.0
        self.register_variable(Real("z_wire", causality=Fmi2Causality.input))
        self.register_variable(Real("F_contact", causality=Fmi2Causality.output))
        for name in ("m1", "m2", "c1", "c2", "k1", "k2", "k_h", "F_static"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        self.state = None

    def _wire_m(self):
        return self.z_wire / 1000.0 if self.mm_and_up else self.z_wire

    def _force(self):
        y1 = self.state[0] if self.state else 0.0
        F = max(0.0, self.F_static + self.k_h * (y1 - (self._wire_m() - self.z0)))
        return -F if self.mm_and_up else F

    def exit_initialization_mode(self):
        self.z0 = self._wire_m()
        self.state = [0.0, 0.0, 0.0, 0.0]
        self.F_contact = self._force()

    def _rates(self, s, dz):
        y1, y2, v1, v2 = s
        spring = self.k1 * (y1 - y2) + self.c1 * (v1 - v2)
        contact = self.k_h * (y1 - dz) if self.F_static + self.k_h * (y1 - dz) > 0 else -self.F_static
        a1 = (-spring - contact) / self.m1
        a2 = (spring - self.k2 * y2 - self.c2 * v2) / self.m2
        return [v1, v2, a1, a2]

    def do_step(self, current_time, step_size):
        dz = self._wire_m() - self.z0
        n = max(1, math.ceil(step_size / 1e-4 - 1e-9))
        h = step_size / n
        s = self.state
        for _ in range(n):
            k1 = self._rates(s, dz)
            k2 = self._rates([x + 0.5 * h * k for x, k in zip(s, k1)], dz)
            k3 = self._rates([x + 0.5 * h * k for x, k in zip(s, k2)], dz)
            k4 = self._rates([x + h * k for x, k in zip(s, k3)], dz)
            s = [x + h / 6 * (a + 2 * b + 2 * c + d) for x, a, b, c, d in zip(s, k1, k2, k3, k4)]
        self.state = s
        self.F_contact = self._force()
        return True
