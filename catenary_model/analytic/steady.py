"""Steady coupled contact forces of one or two pantographs on a string (paper Eqs. 19-30, 45).

The pantograph enters only through its receptance ``Hp(Omega)`` (Eq. 18), a callable taking
an array of angular frequencies [rad/s] and returning complex values [m/N]; any pantograph
model can be used. Point 1 (leading) runs at ``x = v t + L``, point 2 (trailing) at ``x = v t``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from pantograph_model.base import ParameterError, require_positive
from .dispersion import StringParameters
from .profile import HeightProfile
from .receptance import H11 as _H11
from .receptance import receptances

__all__ = [
    "single_contact_force",
    "double_contact_forces",
    "contact_force_std",
    "SteadyResult",
    "steady_contact_forces",
    "sigma_vs_speed",
]

Receptance = Callable[[np.ndarray], np.ndarray]


def single_contact_force(Z, omega, v, params: StringParameters, Hp: Receptance) -> np.ndarray:
    """Contact-force amplitude of a single pantograph, F = -Z / (Hp + H11) [N] (Eqs. 42-43).

    ``Z`` is the complex height amplitude [m] seen by the pantograph at frequency ``omega``.
    """
    omega = np.asarray(omega, dtype=float)
    return -np.asarray(Z) / (Hp(omega) + _H11(omega, v, params))


def double_contact_forces(Z, omega, v, L, params: StringParameters, Hp: Receptance):
    """Contact-force amplitudes (F1 leading, F2 trailing) of two pantographs [N] (Eqs. 24-25, 30).

    Solves, per harmonic,
    ``[[-Hp-H11, -H12], [-H21, -Hp-H22]] [F1, F2] = [Z exp(i Omega L / v), Z]``
    where ``Z`` is the height amplitude at the trailing pantograph.
    """
    omega = np.asarray(omega, dtype=float)
    v = np.asarray(v, dtype=float)
    h11, h12, h21 = receptances(omega, v, L, params)
    hp = Hp(omega)
    with np.errstate(divide="ignore", invalid="ignore"):
        phase = np.where(v > 0, np.exp(1j * omega * np.asarray(L) / np.where(v > 0, v, 1.0)), 1.0)
    Z2 = np.asarray(Z, dtype=complex)
    Z1 = Z2 * phase
    a11 = -hp - h11
    a22 = a11  # H22 = H11
    det = a11 * a22 - h12 * h21
    F1 = (Z1 * a22 + h12 * Z2) / det
    F2 = (a11 * Z2 + h21 * Z1) / det
    return F1, F2


def contact_force_std(F, omega, f_max_hz: float = 20.0) -> np.ndarray:
    """sigma = sqrt(1/2 sum |F_n|^2) over harmonics with Omega_n < 2 pi f_max (Eq. 45).

    ``F`` and ``omega`` broadcast; the sum runs over the last axis.
    """
    F = np.asarray(F)
    keep = np.abs(np.asarray(omega)) < 2.0 * np.pi * f_max_hz
    return np.sqrt(0.5 * np.sum(np.where(keep, np.abs(F) ** 2, 0.0), axis=-1))


@dataclass(frozen=True)
class SteadyResult:
    """Steady contact forces of one or two pantographs for a periodic height profile.

    Attributes
    ----------
    speed : float
        Train speed [m/s].
    separation : float or None
        L [m] for two pantographs, None for one.
    n, omega, Z : ndarray, shape (nh,)
        Harmonic numbers, their frequencies Omega_n = k_n v [rad/s] (Eq. 29) and height
        coefficients at the trailing (or only) pantograph [m].
    F : ndarray, shape (n_pantographs, nh)
        Contact-force amplitudes [N]; row 0 is the single (or leading) pantograph.
    mean_force : float
        F_m [N], which does not change any harmonic.
    f_max_hz : float
        Frequency limit of the harmonics kept [Hz].
    """

    speed: float
    separation: float | None
    n: np.ndarray
    omega: np.ndarray
    Z: np.ndarray
    F: np.ndarray
    mean_force: float
    f_max_hz: float
    labels: tuple[str, ...] = field(default=("single",))

    @property
    def sigma(self) -> np.ndarray:
        """Standard deviation of each pantograph's contact force [N] (Eq. 45)."""
        return contact_force_std(self.F, self.omega, self.f_max_hz)

    def time_history(self, t) -> np.ndarray:
        """F(t) = F_m + sum_n Re(F_n exp(i Omega_n t)) for each pantograph (Eq. 28), shape (np, nt)."""
        t = np.asarray(t, dtype=float)
        keep = np.abs(self.omega) < 2.0 * np.pi * self.f_max_hz
        ph = np.exp(1j * np.outer(self.omega[keep], t))
        return self.mean_force + (self.F[:, keep] @ ph).real

    def statistics(self) -> list[dict]:
        """EN 50317-style figures of each pantograph from the harmonics (mean, sigma, mean +/- 3 sigma)."""
        out = []
        for label, s in zip(self.labels, self.sigma):
            out.append({"pantograph": label, "mean": self.mean_force, "std": float(s),
                        "stat_max": self.mean_force + 3 * float(s),
                        "stat_min": self.mean_force - 3 * float(s)})
        return out


def steady_contact_forces(profile: HeightProfile, speed: float, params: StringParameters,
                          Hp: Receptance, separation: float | None = None,
                          mean_force: float = 0.0, f_max_hz: float = 20.0) -> SteadyResult:
    """Steady contact forces for a periodic initial height z0(x) (Eqs. 26-30).

    Parameters
    ----------
    profile : HeightProfile
        z0 over one span; its harmonics n = 1.. with Omega_n < 2 pi f_max are used.
    speed : float
        v [m/s], > 0.
    separation : float or None
        L [m] > 0 for two pantographs; None for one.
    """
    v = require_positive("speed", speed)
    require_positive("f_max_hz", f_max_hz)
    if separation is not None:
        require_positive("separation", separation)
    N = profile.z.size
    n_all, kn_all, Z_all = profile.harmonics()
    omega_all = kn_all * v
    keep = omega_all < 2.0 * np.pi * f_max_hz
    if not np.any(keep):
        raise ParameterError(
            f"no harmonic of the {profile.span_length:g} m span lies below {f_max_hz:g} Hz at "
            f"{v * 3.6:g} km/h (the first is at {omega_all[0] / (2 * np.pi):.3g} Hz)"
        )
    if keep.all():
        raise ParameterError(
            f"the height profile has {N} samples: too few to resolve harmonics up to "
            f"{f_max_hz:g} Hz at {v * 3.6:g} km/h; give at least "
            f"{int(2 * f_max_hz * profile.span_length / v) + 3} samples per span"
        )
    n, omega, Z = n_all[keep], omega_all[keep], Z_all[keep]
    if separation is None:
        F = single_contact_force(Z, omega, v, params, Hp)[None, :]
        labels = ("single",)
    else:
        F1, F2 = double_contact_forces(Z, omega, v, separation, params, Hp)
        F = np.vstack([F1, F2])
        labels = ("leading", "trailing")
    return SteadyResult(speed=v, separation=separation, n=n, omega=omega, Z=Z, F=F,
                        mean_force=float(mean_force), f_max_hz=float(f_max_hz), labels=labels)


def sigma_vs_speed(profile: HeightProfile, speeds, params: StringParameters, Hp: Receptance,
                   separation: float | None = None, f_max_hz: float = 20.0) -> np.ndarray:
    """sigma of each pantograph for an array of speeds [m/s], in one vectorised evaluation.

    Returns an array of shape (n_pantographs, n_speeds) [N].
    """
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    if np.any(~np.isfinite(speeds)) or np.any(speeds <= 0):
        bad = speeds[~np.isfinite(speeds) | (speeds <= 0)][0]
        raise ParameterError(f"parameter 'speed' must be > 0 m/s (got {bad:g})")
    require_positive("f_max_hz", f_max_hz)
    if separation is not None:
        require_positive("separation", separation)
    n, kn, Z = profile.harmonics()
    if kn[-1] * speeds.max() < 2.0 * np.pi * f_max_hz:
        raise ParameterError(
            f"the height profile has {profile.z.size} samples: too few to resolve harmonics up "
            f"to {f_max_hz:g} Hz at {speeds.max() * 3.6:g} km/h")
    cols = kn * speeds.min() < 2.0 * np.pi * f_max_hz  # harmonics below f_max at some speed
    if not np.any(cols):
        raise ParameterError(f"no harmonic of the profile lies below {f_max_hz:g} Hz at these speeds")
    kn, Z = kn[cols], Z[cols]
    omega = speeds[:, None] * kn[None, :]
    keep = omega < 2.0 * np.pi * f_max_hz
    om = np.where(keep, omega, omega[:, :1])  # unused entries: a kept frequency, masked out below
    Zb = np.broadcast_to(Z, om.shape)
    v = speeds[:, None]
    if separation is None:
        F = single_contact_force(Zb, om, v, params, Hp)[None]
    else:
        F = np.stack(double_contact_forces(Zb, om, v, separation, params, Hp))
    F = np.where(keep, F, 0.0)
    return np.sqrt(0.5 * np.sum(np.abs(F) ** 2, axis=-1))
