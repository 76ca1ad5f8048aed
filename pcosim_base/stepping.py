"""The one integrator contract of every time-stepping model in pcosim.

Catenary realisations, finite elements and pantographs all derive from :class:`TimeStepper`:
the constructor validates everything, :meth:`TimeStepper.step` (in the base class) checks the
step and the inputs, owns time and status and calls the subclass's ``_step_impl``. State
save/restore covers the whole internal state (used by iterative coupling and FMU state).
It lives in the base layer, below both models.
"""
from __future__ import annotations

import copy
import math
from abc import ABC, abstractmethod

import numpy as np

__all__ = ["TimeStepper", "StepError", "HOLD_MODES", "step_derivative_name"]

#: How an input sample is held over a step: ``"zoh"`` the value set at the start of the step
#: is held (FMI's default semantics); ``"foh"`` the value is the one at the end of the step
#: and the input ramps linearly from the previous one; ``"quadratic"`` the value is the one at
#: the end of the step and the input follows the parabola through it and the two previous
#: samples (third-order accurate; for iterative coupling), wherever the samples sit in time
#: (the steps may change: see :meth:`TimeStepper.step_ratio`).
HOLD_MODES = ("zoh", "foh", "quadratic")


def step_derivative_name(output: str, input: str) -> str:
    """The name of the FMU output that carries d(output)/d(input) over the last step (see
    :meth:`TimeStepper.step_jacobian`): ``d<output>_d<input>``, e.g. ``dz_wire_1_dF_contact_1``."""
    return f"d{output}_d{input}"


class StepError(RuntimeError):
    """A step could not be taken (bad step size, non-finite input or state)."""


class TimeStepper(ABC):
    """Base of every time-stepping model.

    Subclasses define ``input_names`` and ``output_names``, set ``self._inputs`` (the current
    input sample, ``float`` array) in their constructor, implement ``_step_impl(h)`` and
    ``outputs()`` and list their internal arrays in ``_state_attrs``.
    """

    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    _state_attrs: tuple[str, ...] = ()
    #: state attributes changed in place (copied when saved); all others are only ever
    #: replaced by new objects, so saving a reference is exact and cheap
    _mutable_state: tuple[str, ...] = ()

    def __init__(self, hold: str = "zoh") -> None:
        if hold not in HOLD_MODES:
            raise ValueError(f"parameter 'hold' must be one of {HOLD_MODES} (got {hold!r})")
        self.hold = hold
        self.time = 0.0
        self.n_steps = 0
        self.last_step = None  # the size of the last step taken [s]; in _step_impl, the one before
        self._inputs = np.zeros(len(self.input_names))
        self._prev_inputs = self._inputs.copy()
        self._prev2_inputs = self._inputs.copy()

    # -- inputs and outputs -------------------------------------------------------------
    def set_inputs(self, values) -> None:
        """Set the input sample (all inputs, in ``input_names`` order)."""
        v = np.array(values, dtype=float).reshape(-1)  # a new array: _inputs is never mutated
        if v.size != len(self.input_names):
            raise ValueError(f"expected {len(self.input_names)} inputs {self.input_names}, got {v.size}")
        if not math.isfinite(v.sum()):
            bad = [n for n, x in zip(self.input_names, v) if not math.isfinite(x)]
            raise StepError(f"input(s) {bad} not finite at t = {self.time:.6g} s")
        self._inputs = v

    def set_input(self, name: str, value: float) -> None:
        try:
            i = self.input_names.index(name)
        except ValueError:
            raise KeyError(f"unknown input {name!r}; inputs are {list(self.input_names)}") from None
        v = self._inputs.copy()
        v[i] = value
        self.set_inputs(v)

    @abstractmethod
    def outputs(self) -> np.ndarray:
        """Current outputs, in ``output_names`` order."""

    # -- time stepping ---------------------------------------------------------------------
    def step(self, h: float) -> np.ndarray:
        """Advance by ``h`` [s] with the current inputs; returns the outputs at the new time."""
        h = float(h)
        if not (math.isfinite(h) and h > 0.0):
            raise StepError(f"step size must be > 0 s (got {h:g})")
        self._step_impl(h)
        self.last_step = h
        self._prev2_inputs = self._prev_inputs
        self._prev_inputs = self._inputs
        self.n_steps += 1
        self.time += h
        out = self.outputs()
        if not math.isfinite(out.sum()):
            raise StepError(f"non-finite output at t = {self.time:.6g} s: the model diverged")
        return out

    def step_jacobian(self) -> np.ndarray:
        """d outputs(t_n+1) / d inputs(t_n+1) of the last step: how the outputs at its end
        would change with the input sample it was given (the end value with "foh" and
        "quadratic", the held value with "zoh"), the state at its start and the earlier
        samples fixed; shape (outputs, inputs). Where the model is piecewise linear (a
        contact lost, a dropper slack) it is the derivative of the piece the step ended on.
        A co-simulation master uses it for a Newton update of the coupling."""
        raise NotImplementedError(f"{type(self).__name__} does not give its step's derivatives")

    @abstractmethod
    def _step_impl(self, h: float) -> None:
        """Advance the internal state by h; inputs ``self._inputs`` (newest), ``self._prev_inputs``
        and ``self._prev2_inputs`` (the two before)."""

    # -- state -----------------------------------------------------------------------------
    _BASE_STATE = ("time", "n_steps", "last_step", "_inputs", "_prev_inputs", "_prev2_inputs")

    def step_ratio(self, h: float) -> float:
        """The last step's size over ``h``: where the samples of a quadratic input hold sit
        (at -ratio, 0 and 1 steps of h); 1 before the first step."""
        return 1.0 if self.last_step is None else self.last_step / h

    def get_state(self) -> dict:
        """The whole internal state (what is changed in place is copied)."""
        state = {n: getattr(self, n) for n in self._BASE_STATE + self._state_attrs}
        for n in self._mutable_state:
            state[n] = _copy(state[n])
        return state

    def set_state(self, state: dict) -> None:
        """Restore a state returned by :meth:`get_state` (exactly; the state stays reusable)."""
        for n, v in state.items():
            setattr(self, n, v)
        for n in self._mutable_state:
            setattr(self, n, _copy(state[n]))


def _copy(value):
    if isinstance(value, np.ndarray):
        return value.copy()
    if isinstance(value, (int, float, complex, bool, str, type(None))):
        return value
    return copy.deepcopy(value)
