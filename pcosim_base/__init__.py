"""The base layer of pcosim: what the models, the FMUs and the master all build on, and
which imports nothing of pcosim itself.

- :mod:`pcosim_base.errors` -- the user-error types (:class:`InputError`, the base of every
  error the input causes, and :class:`ParameterError`) and the range checks that raise them;
- :mod:`pcosim_base.tomlfile` -- the TOML reader of every input file (:func:`read_toml`);
- :mod:`pcosim_base.stepping` -- the one integrator contract of every time-stepping model
  (:class:`TimeStepper`).
"""
from .errors import (InputError, ParameterError, require, require_finite, require_in_range, require_nonnegative,
                     require_positive)
from .stepping import HOLD_MODES, StepError, TimeStepper, step_derivative_name
from .tomlfile import read_toml

__all__ = ["InputError", "ParameterError", "require", "require_finite", "require_in_range", "require_nonnegative",
           "require_positive", "read_toml", "TimeStepper", "StepError", "HOLD_MODES", "step_derivative_name"]
