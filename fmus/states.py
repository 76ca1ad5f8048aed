"""The FMI 2.0 states of an instance (the Reference FMUs' names), what may be set in each,
and the refusal of a call that its state does not allow."""
from __future__ import annotations

from pythonfmu.enums import Fmi2Status

__all__ = ["STATES", "SETTABLE_IN", "Refused", "WHERE", "set_state", "fail", "require_state"]

#: FMI states (Reference FMUs' names) in which each kind of variable may be set
SETTABLE_IN = {
    ("input", None): ("instantiated", "initialization", "stepping"),
    ("parameter", "fixed"): ("instantiated", "initialization"),
    ("parameter", "tunable"): ("instantiated", "initialization", "stepping"),
}
STATES = ("instantiated", "initialization", "stepping", "terminated", "error")


class Refused(Exception):
    """A call the FMU refuses; the reason is logged (status error) when it is raised."""

    def __init__(self, slave, call: str, reason: str):
        super().__init__(reason)
        slave.log(f"{call} refused: {reason}", Fmi2Status.error)


WHERE = {
    "instantiated": lambda s: "the instance is not initialised yet (fmi2EnterInitializationMode, then "
                              "fmi2ExitInitializationMode)",
    "initialization": lambda s: "the instance is in initialisation mode (fmi2ExitInitializationMode first)",
    "stepping": lambda s: "the instance is initialised already",
    "terminated": lambda s: "the instance is terminated",
    "error": lambda s: (f"the instance failed ({s.__dict__.get('_fmi_failure', 'see above')}): restore a saved "
                        "FMU state (fmi2SetFMUstate), reset or free it"),
}


def set_state(slave, state: str) -> None:
    slave._fmi_state = state
    settable = slave.__dict__.get("_settable")
    if settable is not None:
        slave._settable_now = settable[state]


def fail(slave, reason: str) -> None:
    """The instance cannot go on: further steps are refused until a state is restored."""
    slave._fmi_failure = reason
    set_state(slave, "error")


def require_state(slave, call: str, *states: str) -> None:
    state = slave.__dict__.get("_fmi_state", "instantiated")
    if state not in states:
        raise Refused(slave, call, WHERE[state](slave))



