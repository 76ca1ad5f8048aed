"""Lumped pantograph models (numpy/scipy only, no FMI), and the base layer of pcosim.

The pantograph: :class:`PantographParameters` (typed, SI units, TOML), the chain's
matrices and receptance Hp (:class:`LumpedPantograph`, Eq. 18) and its exact time stepping
in penalty contact (:class:`PantographDynamics`).

The base layer, which ``catenary_model`` and ``orchestrator`` build on too (this package
imports neither of them):

- :mod:`pantograph_model.stepping` -- the one integrator contract of every time-stepping
  model (:class:`TimeStepper`);
- :mod:`pantograph_model.base` -- the user-error types (:class:`InputError`, the base of every
  error the input causes, and :class:`ParameterError`), the range checks and the TOML reader.
"""
from .base import InputError, ParameterError, read_toml
from .dynamics import PantographDynamics
from .lumped import LumpedPantograph
from .parameters import EN50318_PANTOGRAPH, SEED_PANTOGRAPH, SEED_UPLIFT, PantographParameters
from .stepping import HOLD_MODES, StepError, TimeStepper

__all__ = ["InputError", "ParameterError", "read_toml", "LumpedPantograph", "PantographParameters",
           "SEED_PANTOGRAPH", "EN50318_PANTOGRAPH", "SEED_UPLIFT", "PantographDynamics", "TimeStepper",
           "StepError", "HOLD_MODES"]
