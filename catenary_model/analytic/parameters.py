"""Typed parameters of the analytical string models (SI units) and the paper's relations.

ASM1 (paper Eq. 2): ``mu w_tt - T w_xx + c w_t + k w = p``.
ASM2 (paper Eq. 7): ``mu w_tt - T w_xx + (alpha mu + beta k) w_t - beta T w_xxt + k w = p``.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from pcosim_base import ParameterError, require_nonnegative, require_positive

__all__ = [
    "ASM1Parameters",
    "ASM2Parameters",
    "PARAMETER_LIMITS",
    "SEED_ASM2",
    "support_stiffness_from_vertical_stiffness",
    "vertical_stiffness",
    "critical_speed",
    "max_mean_contact_force",
    "kmh_to_ms",
]


#: The largest value of each string parameter (SI) the models take: far beyond any catenary
#: (contact wires are tensioned to 10-40 kN, weigh 1-2 kg/m), small enough that the wave
#: speeds and damping rates stay numbers the closed forms and fits can work with.
PARAMETER_LIMITS = {"T": (1e6, "N"), "k": (1e7, "N/m^2"), "mu": (1e3, "kg/m"), "alpha": (1e3, "1/s"),
                    "beta": (1.0, "s"), "c": (1e6, "N s/m^2")}


def _below_limits(p) -> None:
    for name, (high, unit) in PARAMETER_LIMITS.items():
        value = getattr(p, name, None)
        if value is not None and not value <= high:
            raise ParameterError(f"parameter '{name}' must be at most {high:g} {unit} (got {value:g})")


@dataclass(frozen=True)
class ASM2Parameters:
    """Tensioned string on a visco-elastic layer with Kelvin-Voigt damping (Eq. 7)."""

    T: float = 31_500.0  # string tension [N]
    k: float = 51.15  # support stiffness per unit length [N/m^2]
    mu: float = 1.4735  # linear density [kg/m]
    alpha: float = 0.0125  # mass-proportional Rayleigh coefficient [1/s]
    beta: float = 1.0e-4  # stiffness-proportional Rayleigh coefficient [s]

    def __post_init__(self) -> None:
        require_positive("T", self.T)
        require_positive("k", self.k)
        require_positive("mu", self.mu)
        require_nonnegative("alpha", self.alpha)
        require_nonnegative("beta", self.beta)
        _below_limits(self)
        if self.alpha == 0.0 and self.beta == 0.0:
            raise ParameterError(
                "parameters 'alpha' and 'beta' must not both be 0: the steady solution "
                "needs some damping (got alpha=0, beta=0)"
            )

    @property
    def c(self) -> float:
        """Equivalent viscous coefficient of the support, alpha*mu + beta*k [N s/m^2] (Eq. 7)."""
        return self.alpha * self.mu + self.beta * self.k

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class ASM1Parameters:
    """Tensioned string on a visco-elastic layer with viscous damping c (Eq. 2).

    ASM1 is ASM2 with ``beta = 0`` and its own damping coefficient ``c``.
    """

    T: float = ASM2Parameters.T  # string tension [N]
    k: float = ASM2Parameters.k  # support stiffness per unit length [N/m^2]
    mu: float = ASM2Parameters.mu  # linear density [kg/m]
    c: float = ASM2Parameters.alpha * ASM2Parameters.mu  # viscous damping of the support per unit length [N s/m^2]

    def __post_init__(self) -> None:
        require_positive("T", self.T)
        require_positive("k", self.k)
        require_positive("mu", self.mu)
        require_positive("c", self.c)
        _below_limits(self)

    @property
    def beta(self) -> float:
        """ASM1 has no Kelvin-Voigt term on the string [s]."""
        return 0.0

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


#: The values fitted to the paper's FE model (Sec. 4, Appendix A).
SEED_ASM2 = ASM2Parameters()


def support_stiffness_from_vertical_stiffness(kz: float, T: float) -> float:
    """Support stiffness k [N/m^2] that gives a static vertical stiffness kz [N/m] (Eq. 32)."""
    require_positive("k_z", kz)
    require_positive("T", T)
    return kz**2 / (4.0 * T)


def vertical_stiffness(params: ASM1Parameters | ASM2Parameters) -> float:
    """Static point stiffness k_z = 1/H11(v=0, Omega=0) = 2 sqrt(k T) [N/m] (Eq. 31)."""
    return 2.0 * math.sqrt(params.k * params.T)


def critical_speed(params: ASM1Parameters | ASM2Parameters) -> float:
    """ASM1 critical (wave) speed v_c = sqrt(T/mu) [m/s] (Sec. 3.1)."""
    return math.sqrt(params.T / params.mu)


def max_mean_contact_force(speed_kmh):
    """Largest mean contact force allowed for AC lines, F_m = 0.00097 v^2 + 70 [N], v in km/h.

    Paper Eq. 41 (its OCR reads the coefficient as 0.0097, a misprint: 0.00097 gives the
    paper's own forces).
    """
    v = np.asarray(speed_kmh, dtype=float)
    return 0.00097 * v**2 + 70.0


def kmh_to_ms(speed_kmh):
    """Convert km/h to m/s."""
    return np.asarray(speed_kmh, dtype=float) / 3.6
