"""The algorithms by name (:data:`ALGORITHMS`, the values of a scenario's ``[run] algorithm``)
and :func:`make_algorithm`, the algorithm of a scenario's run settings.
"""
from __future__ import annotations

from .adaptive import Adaptive
from .auto import Auto
from .base import Algorithm
from .explicit import GaussSeidel, Jacobi
from .iterative import Iterative

__all__ = ["ALGORITHMS", "make_algorithm"]


#: The algorithms by name (the scenario's ``[run] algorithm``), in the order documented.
ALGORITHMS = tuple(c.name for c in (Jacobi, GaussSeidel, Iterative, Auto, Adaptive))


def make_algorithm(run, names: list[str]) -> Algorithm:
    """The algorithm of a scenario's run settings ``run`` (validated), for instances ``names``."""
    order = [names.index(n) for n in run.order] if run.order else list(range(len(names)))
    if run.algorithm == Jacobi.name:
        return Jacobi()
    if run.algorithm == GaussSeidel.name:
        return GaussSeidel(order)
    if run.algorithm == Auto.name:
        return Auto(run.tolerance, run.max_iterations, run.relaxation, order, run.acceleration)
    if run.algorithm == Adaptive.name:
        return Adaptive(run.tolerance, run.max_iterations, run.relaxation, order, run.acceleration,
                        run.error_tolerance, run.step, run.max_step)
    return Iterative(run.tolerance, run.max_iterations, run.relaxation, order, run.acceleration)
