"""The ASM2 receptances realised in time, for the ``CatenaryASM2`` FMU.

:mod:`.vectfit` fits rational models to frequency responses; :mod:`.fit` fits each
moving-frame receptance as a rational model times a transport delay and measures its
error; :mod:`.stepper` steps the fitted poles exactly (:class:`ASM2Realization`, a
:class:`~pcosim_base.stepping.TimeStepper`).
"""
from .fit import ReceptanceFit, clear_fit_cache, fit_receptance, resonance_frequency_hz, use_fit_store
from .stepper import ASM2Realization
from .vectfit import RationalModel, vector_fit

__all__ = ["RationalModel", "vector_fit", "ReceptanceFit", "fit_receptance", "clear_fit_cache", "resonance_frequency_hz",
           "use_fit_store", "ASM2Realization"]
