"""FMU `Pantograph3Mass`: the paper's 3-mass pantograph in penalty contact (FMI 2.0 CS, pythonfmu).

Input ``z_wire`` [m]; outputs ``F_contact`` [N] (> 0 pushes the pantograph down) and ``z_head``
[m]. The head starts in static contact with the first wire height it is given, carrying
exactly ``F_static``. The physics is ``pantograph_model.PantographDynamics``.
"""
from pcosim_fmu_support import LumpedPantographSlave, pin_globals


class Pantograph3Mass(LumpedPantographSlave):
    author = "pcosim"
    description = "3-mass pantograph (Table A.5 of the seed paper), penalty contact with loss of contact"
    DEFAULTS = dict(m=(6.6, 5.8, 5.8), c=(0.0, 0.0, 70.0), k=(7000.0, 14100.0, 80.0),
                    k_h=50_000.0, F_static=157.3)


pin_globals(globals())  # balances a reference pythonfmu's loader releases (see pcosim_fmu_support)
