"""Lumped pantograph models (numpy/scipy only, no FMI).

:class:`PantographParameters` (typed, SI units, TOML), the chain's matrices and receptance
Hp (:class:`LumpedPantograph`, Eq. 18) and its exact time stepping in penalty contact
(:class:`PantographDynamics`, a :class:`pcosim_base.TimeStepper`).
"""
from .dynamics import PantographDynamics
from .lumped import LumpedPantograph
from .parameters import EN50318_PANTOGRAPH, MAX_STATIC_UPLIFT, SEED_PANTOGRAPH, SEED_UPLIFT, PantographParameters

__all__ = ["LumpedPantograph", "PantographParameters", "SEED_PANTOGRAPH", "EN50318_PANTOGRAPH", "SEED_UPLIFT",
           "MAX_STATIC_UPLIFT", "PantographDynamics"]
