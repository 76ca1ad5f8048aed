"""Test-only FMU: the 3-mass pantograph that sends its own process a SIGINT (what Ctrl-C
sends) while it leaves initialisation: a Ctrl-C during the set-up of a run, with no timing."""
import os
import signal
from dataclasses import replace

from pantograph_model import SEED_PANTOGRAPH, SEED_UPLIFT
from pcosim_fmus.wrapper import pin_globals
from pcosim_fmus.lumped import LumpedPantographSlave


class InterruptingSetupPantograph(LumpedPantographSlave):
    PARAMETERS = replace(SEED_PANTOGRAPH, F_static=SEED_UPLIFT)

    def exit_initialization_mode(self):
        os.kill(os.getpid(), signal.SIGINT)
        super().exit_initialization_mode()


pin_globals(globals())
