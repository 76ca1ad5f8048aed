"""Coupling algorithms of the co-simulation master: Jacobi, Gauss-Seidel and iterative
(strong) coupling. An algorithm advances an :class:`~orchestrator.execution.Execution` by
one communication step; it knows the execution's nodes (their FMU instances, inputs and
the outputs they read), not the scenario file.

One module per family: :mod:`.base` (the :class:`Algorithm` interface), :mod:`.explicit`
(Jacobi, Gauss-Seidel), :mod:`.iterative` (strong coupling and its accelerations),
:mod:`.auto`, :mod:`.adaptive` (the adaptive step) and :mod:`.registry` (the algorithms by
name, :func:`make_algorithm`). Their public names are imported from here.
"""
from .adaptive import Adaptive
from .auto import Auto
from .base import INPUT_INTERPOLATION, Algorithm
from .explicit import GaussSeidel, Jacobi
from .iterative import ACCELERATIONS, IQN_FILTER, REUSE_STEPS, ROUNDING_FLOOR, Iterative
from .registry import ALGORITHMS, make_algorithm

__all__ = ["Algorithm", "Jacobi", "GaussSeidel", "Iterative", "Auto", "Adaptive", "ALGORITHMS", "make_algorithm",
           "ROUNDING_FLOOR", "INPUT_INTERPOLATION", "ACCELERATIONS", "REUSE_STEPS", "IQN_FILTER"]
