"""FMU `Pantograph2Mass`: a 2-mass pantograph in penalty contact (FMI 2.0 CS, pythonfmu).

Defaults: the EN 50318 reference pantograph as given by secondary sources
(``pantograph_model.EN50318_PANTOGRAPH``). Same interface as ``Pantograph3Mass``: a drop-in
replacement.
"""
from pantograph_model import EN50318_PANTOGRAPH
from pcosim_fmus.lumped import LumpedPantographSlave
from pcosim_fmus.wrapper import pin_globals


class Pantograph2Mass(LumpedPantographSlave):
    author = "pcosim"
    description = "2-mass pantograph (EN 50318 reference values, secondary sources), penalty contact"
    PARAMETERS = EN50318_PANTOGRAPH


pin_globals(globals())  # work-arounds for pythonfmu's native wrapper (see pcosim_fmus.wrapper)
