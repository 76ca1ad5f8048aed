"""Test-only FMU: the 3-mass pantograph that sends its own process a signal when a step
reaches t = 1 s: SIGINT (what Ctrl-C sends) or the one named in the environment variable
PCOSIM_TEST_SIGNAL (e.g. SIGTERM): an interrupt at a known moment of a run, with no timing."""
import os
import signal
from dataclasses import replace

from pantograph_model import SEED_PANTOGRAPH, SEED_UPLIFT
from pcosim_fmus.wrapper import pin_globals
from pcosim_fmus.lumped import LumpedPantographSlave


class InterruptingPantograph(LumpedPantographSlave):
    PARAMETERS = replace(SEED_PANTOGRAPH, F_static=SEED_UPLIFT)

    def do_step(self, current_time, step_size):
        if current_time < 1.0 <= current_time + step_size:
            os.kill(os.getpid(), getattr(signal, os.environ.get("PCOSIM_TEST_SIGNAL", "SIGINT")))
        return super().do_step(current_time, step_size)


pin_globals(globals())
