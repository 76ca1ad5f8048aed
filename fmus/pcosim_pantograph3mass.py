"""FMU `Pantograph3Mass`: the paper's 3-mass pantograph in penalty contact (FMI 2.0 CS, pythonfmu).

Input ``z_wire`` [m]; outputs ``F_contact`` [N] (> 0 pushes the pantograph down) and ``z_head``
[m]. The head starts in static contact with the first wire height it is given, carrying
exactly ``F_static``. The physics is ``pantograph_model.PantographDynamics``; the start
values are ``pantograph_model.SEED_PANTOGRAPH`` with the uplift ``SEED_UPLIFT``.
"""
from dataclasses import replace

from pantograph_model import SEED_PANTOGRAPH, SEED_UPLIFT
from pcosim_fmus.lumped import LumpedPantographSlave
from pcosim_fmus.wrapper import pin_globals


class Pantograph3Mass(LumpedPantographSlave):
    author = "pcosim"
    description = "3-mass pantograph (Table A.5 of the seed paper), penalty contact with loss of contact"
    PARAMETERS = replace(SEED_PANTOGRAPH, F_static=SEED_UPLIFT)


pin_globals(globals())  # work-arounds for pythonfmu's native wrapper (see pcosim_fmus.wrapper)
