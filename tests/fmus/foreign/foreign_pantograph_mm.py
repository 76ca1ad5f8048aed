"""The foreign pantograph with another convention: wire height in mm, and the force on the
pantograph, positive upwards (minus the contact force). Built with `pythonfmu build`, with
foreign_pantograph.py as a project file."""
from foreign_pantograph import ForeignPantograph


class ForeignPantographMmUp(ForeignPantograph):
    description = "2-mass pantograph, RK4, no units, z_wire in mm, force on the pantograph (up)"
    mm_and_up = True
