"""Lumped pantograph models (numpy/scipy only, no FMI)."""
from ._checks import ParameterError
from .lumped import LumpedPantograph
from .parameters import SEED_PANTOGRAPH, PantographParameters

__all__ = ["ParameterError", "LumpedPantograph", "PantographParameters", "SEED_PANTOGRAPH"]
from .dynamics import PantographDynamics  # noqa: E402
from .stepping import HOLD_MODES, StepError, TimeStepper  # noqa: E402

__all__ += ["PantographDynamics", "TimeStepper", "StepError", "HOLD_MODES"]
