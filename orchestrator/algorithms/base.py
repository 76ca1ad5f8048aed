"""The base of the coupling algorithms: :class:`Algorithm`, the interface an algorithm
offers the execution, and the FMU parameter by which an algorithm asks pcosim's FMUs how to
reconstruct their inputs over a step.
"""
from __future__ import annotations

__all__ = ["Algorithm", "INPUT_INTERPOLATION"]

#: The FMU parameter of pcosim's FMUs that selects how an input is reconstructed over a
#: step (0 held, 1 ramped from the previous value, 2 the parabola through the last three).
INPUT_INTERPOLATION = "input_interpolation"


class Algorithm:
    """A coupling algorithm: advances an execution by one communication step.

    Before the FMUs leave initialisation the execution asks :meth:`parameter_defaults` for
    parameter values the algorithm wants of each instance (the scenario's values win), and
    calls :meth:`prepare` once after initialisation; :meth:`step` advances the FMUs from
    ``exe.time`` by ``exe.step_size`` and returns the number of sweeps it took (the execution
    then moves its time on).
    """

    name = ""

    def check(self, fmus: dict) -> None:
        """Refuse, before anything is instantiated, FMUs this algorithm cannot drive
        (``fmus``: instance name -> its model description)."""

    def describe(self) -> str:
        """How the algorithm couples this system, for the run's summary."""
        return self.name

    def parameter_defaults(self, variables: dict) -> dict:
        """Parameters to set on an instance with these FMU variables, unless the scenario does."""
        return {}

    def prepare(self, exe) -> None:
        """Set up for ``exe`` (initialised, not yet stepped)."""

    def step(self, exe) -> int:
        raise NotImplementedError
