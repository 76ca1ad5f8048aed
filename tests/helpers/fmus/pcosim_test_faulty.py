"""Test-only FMU: the 3-mass pantograph with a fault injected from t = ``fault_time`` on.

``fault`` (String parameter) picks the fault: "raise" (a logged error, the call fails),
"nan" (the contact force becomes NaN), "absurd" (the contact force becomes 1e9 N), "discard"
(``doStep`` returns fmi2Discard), "hang" (``doStep`` never returns, sleeping), "stubborn"
(never returns and swallows every exception sent to stop it); "" runs without a fault.
"""
import time
from dataclasses import replace

from pythonfmu.enums import Fmi2Status

from pantograph_model import SEED_PANTOGRAPH, SEED_UPLIFT
from pcosim_fmus.wrapper import pin_globals
from pcosim_fmus.lumped import LumpedPantographSlave
from pcosim_fmus.variables import get_reals

FAULTS = ("", "raise", "nan", "absurd", "discard", "hang", "stubborn")


class FaultyPantograph(LumpedPantographSlave):
    PARAMETERS = replace(SEED_PANTOGRAPH, F_static=SEED_UPLIFT)

    def do_step(self, current_time, step_size):
        if not self.fault or current_time < self.fault_time - 1e-12:
            return super().do_step(current_time, step_size)
        if self.fault == "raise":
            self.log("the head sensor broke", Fmi2Status.error)
            raise RuntimeError("the head sensor broke")
        if self.fault == "discard":
            return False
        if self.fault == "hang":
            while True:
                time.sleep(0.02)
        if self.fault == "stubborn":
            while True:
                try:
                    time.sleep(0.02)
                except BaseException:  # noqa: B036 - the fault is to swallow everything
                    pass
        ok = super().do_step(current_time, step_size)
        self.F_contact = float("nan") if self.fault == "nan" else 1e9
        self._faulted = True
        return ok

    def get_real(self, vrs):
        if getattr(self, "_faulted", False):  # the faulty force, not refreshed from z_wire
            return get_reals(self, vrs)
        return super().get_real(vrs)


FaultyPantograph.TABLE = FaultyPantograph.TABLE + [
    ("fault", "parameter", "fixed", "", f"the fault injected: one of {list(FAULTS)}", ""),
    ("fault_time", "parameter", "fixed", "s", "when the fault starts", 0.25),
]

pin_globals(globals())
