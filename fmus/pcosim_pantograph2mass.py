"""FMU `Pantograph2Mass`: a 2-mass pantograph in penalty contact (FMI 2.0 CS, pythonfmu).

Defaults: the EN 50318 reference pantograph as given by secondary sources
(``../shared/reference/en50318_2002.md``: m = 7.2, 15 kg; k = 4200, 50 N/m; c = 10, 90 N s/m;
about 120 N), k_h = 50 kN/m. Same interface as ``Pantograph3Mass``: a drop-in replacement.
"""
from pcosim_fmu_support import LumpedPantographSlave, pin_globals


class Pantograph2Mass(LumpedPantographSlave):
    author = "pcosim"
    description = "2-mass pantograph (EN 50318 reference values, secondary sources), penalty contact"
    DEFAULTS = dict(m=(7.2, 15.0), c=(10.0, 90.0), k=(4200.0, 50.0), k_h=50_000.0, F_static=120.0)


pin_globals(globals())  # balances a reference pythonfmu's loader releases (see pcosim_fmu_support)
