"""The elements a scenario is made of, as plain data: its FMU instances, the connections
between them and what a validated connection carries (:class:`Coupling`), the pantographs'
roles, the run settings and the evaluation window; and :class:`ScenarioError`, the error of
a scenario that cannot be run as written. The module imports nothing of the master, so
that every module of it can use these (the tick arithmetic raises ScenarioError).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from pcosim_base import InputError

__all__ = ["ScenarioError", "Instance", "Connection", "Coupling", "PantographRole", "RunSettings", "Evaluation",
           "FILTER_ORDERS", "split_ref"]


class ScenarioError(InputError):
    """The scenario cannot be run as written (the message says where and what is valid)."""


@dataclass(frozen=True)
class Instance:
    name: str
    fmu: str  # a name known to `pcosim build` or a path to an .fmu file
    parameters: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    """An output feeding an input, with an optional linear transformation (as SSP's
    ``LinearTransformation``): the input gets ``factor * value + offset``, the value being the
    output converted to the input's unit."""

    source: str  # "instance.variable" (an output)
    target: str  # "instance.variable" (an input)
    factor: float = 1.0
    offset: float = 0.0

    def split(self):
        return split_ref(self.source), split_ref(self.target)


@dataclass(frozen=True)
class Coupling:
    """How a validated connection carries its value: ``input = factor * output + offset``
    (the unit conversion and the connection's transformation together), and what had to be
    assumed about the units (``note``, empty when nothing was)."""

    source: str
    target: str
    factor: float = 1.0
    offset: float = 0.0
    note: str = ""


@dataclass(frozen=True)
class PantographRole:
    """Which variables are a pantograph's contact force, contact position and wire height."""

    name: str
    force: str
    position: str
    height: str = ""
    uplift: str = ""  # steady-arm uplift near this pantograph [m] (FE catenary)
    # its lumped chain {m, c, k (lists, head first), k_h}: its receptance for the closed form
    lumped: dict | None = field(default=None, hash=False)


@dataclass(frozen=True)
class RunSettings:
    stop_time: float = 20.0  # [s]
    step: float = 1e-3  # communication step [s]
    algorithm: str = "jacobi"
    order: tuple[str, ...] = ()  # Gauss-Seidel order (default: the instances' order)
    tolerance: float = 1e-9  # iterative: max relative change of any coupled input
    max_iterations: int = 20
    relaxation: float = 1.0
    acceleration: str = "auto"  # iterative: how the torn inputs are updated (algorithms.ACCELERATIONS)
    error_estimate: bool = True  # the summary's error estimate (companion runs at 2 and 4 steps)
    error_tolerance: float = 1e-4  # adaptive: local error of the coupled outputs, relative to their range
    max_step: float | None = None  # adaptive: the longest step [s] (default 16 x step)
    record_every: int = 1
    force_limit: float = 1e5  # [N]: a contact force beyond this ends the run as diverged
    height_limit: float = 100.0  # [m]: a contact-wire height (or uplift) beyond this likewise
    call_timeout: float = 600.0  # [s]: the FMU calls of one communication step at most
    setup_timeout: float = 3600.0  # [s]: the FMUs' set-up (instantiation to initialisation) at most


@dataclass(frozen=True)
class Evaluation:
    """EN 50317 evaluation window in time [s] and the low-pass of the contact force [Hz]."""

    start: float = 0.0
    end: float | None = None
    lowpass_hz: float = 20.0
    span_length: float | None = None  # [m]: report how sigma moves if one more span is left out
    filter: str = "butterworth"  # the low-pass of std, max, min (stats.FILTERS): zero-phase Butterworth or ideal
    filter_order: int = 4  # the Butterworth's order (FILTER_ORDERS)


#: The orders ``[evaluation] filter_order`` may take (first, last)
FILTER_ORDERS = (1, 10)


def split_ref(ref: str) -> tuple[str, str]:
    """(instance, variable) of a reference 'instance.variable'."""
    if not isinstance(ref, str) or "." not in ref:
        raise ScenarioError(f"'{ref}' must be 'instance.variable'")
    inst, var = ref.split(".", 1)
    return inst, var
