"""Lumped pantograph models (numpy/scipy only, no FMI)."""
from ._checks import ParameterError
from .lumped import LumpedPantograph
from .parameters import SEED_PANTOGRAPH, PantographParameters

__all__ = ["ParameterError", "LumpedPantograph", "PantographParameters", "SEED_PANTOGRAPH"]
