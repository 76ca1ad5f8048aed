"""Test-only FMU: the 3-mass pantograph that sends its own process a SIGINT (what Ctrl-C
sends) when a step reaches t = 1 s: a Ctrl-C at a known moment of a run, with no timing."""
import os
import signal
from dataclasses import replace

from pantograph_model import SEED_PANTOGRAPH, SEED_UPLIFT
from pcosim_fmu_support import LumpedPantographSlave, pin_globals


class InterruptingPantograph(LumpedPantographSlave):
    PARAMETERS = replace(SEED_PANTOGRAPH, F_static=SEED_UPLIFT)

    def do_step(self, current_time, step_size):
        if current_time < 1.0 <= current_time + step_size:
            os.kill(os.getpid(), signal.SIGINT)
        return super().do_step(current_time, step_size)


pin_globals(globals())
