"""Lumped pantograph models (numpy only, no FMI).

:class:`PantographParameters` (typed, SI units, TOML), the chain's matrices and receptance
Hp (:class:`LumpedPantograph`, Eq. 18) and its exact time stepping in penalty contact
(:class:`PantographDynamics`, a :class:`pcosim_base.TimeStepper`).
"""
from pcosim_base.lazy import lazy_exports

#: The public names and the module of each, imported when first used.
_EXPORTS = {"PantographDynamics": ".dynamics", "LumpedPantograph": ".lumped",
            **dict.fromkeys(("PantographParameters", "SEED_PANTOGRAPH", "EN50318_PANTOGRAPH", "SEED_UPLIFT",
                             "MAX_STATIC_UPLIFT"), ".parameters")}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
