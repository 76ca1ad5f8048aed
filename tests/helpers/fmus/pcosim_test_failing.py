"""Test-only FMU: the 3-mass pantograph that fails with a logged error from t = 0.25 s on."""
from dataclasses import replace

from pythonfmu.enums import Fmi2Status

from pantograph_model import SEED_PANTOGRAPH, SEED_UPLIFT
from pcosim_fmu_support import LumpedPantographSlave, pin_globals


class FailingPantograph(LumpedPantographSlave):
    PARAMETERS = replace(SEED_PANTOGRAPH, F_static=SEED_UPLIFT)

    def do_step(self, current_time, step_size):
        if current_time >= 0.25:
            self.log("the head sensor broke", Fmi2Status.error)
            raise RuntimeError("the head sensor broke")
        return super().do_step(current_time, step_size)


pin_globals(globals())
