"""Steady coupled contact forces of N pantographs on a string (paper Eqs. 19-30, 45).

The pantograph enters only through its receptance ``Hp(Omega)`` (Eq. 18), a callable taking
an array of angular frequencies [rad/s] and returning complex values [m/N]; any pantograph
model can be used, and each pantograph may have its own. Pantograph i runs at
``x = v t + d_i`` (:mod:`catenary_model.contacts`: d_1 > ... > d_N = 0, point 1 leading); two
pantographs are the paper's case, point 1 at ``x = v t + L`` and point 2 at ``x = v t``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from pcosim_base import ParameterError, require_positive

from ..contacts import check_offsets
from .dispersion import StringParameters, poles
from .profile import HeightProfile
from .receptance import H11 as _H11
from .receptance import receptances, residue_sum

__all__ = [
    "single_contact_force",
    "double_contact_forces",
    "multiple_contact_forces",
    "contact_force_std",
    "SteadyResult",
    "steady_contact_forces",
    "sigma_vs_speed",
    "arrangement",
    "pantograph_labels",
]

Receptance = Callable[[np.ndarray], np.ndarray]


def single_contact_force(Z, omega, v, params: StringParameters, Hp: Receptance) -> np.ndarray:
    """Contact-force amplitude of a single pantograph, F = -Z / (Hp + H11) [N] (Eqs. 42-43).

    ``Z`` is the complex height amplitude [m] seen by the pantograph at frequency ``omega``.
    """
    omega = np.asarray(omega, dtype=float)
    return -np.asarray(Z) / (Hp(omega) + _H11(omega, v, params))


def receptance_values(Hp, omega, n: int) -> list:
    """Each pantograph's receptance at ``omega``: ``Hp`` is one callable for all or a
    sequence of ``n``."""
    if callable(Hp):
        h = Hp(omega)
        return [h] * n
    Hp = list(Hp)
    if len(Hp) != n:
        raise ParameterError(f"parameter 'Hp' must be one receptance or one per pantograph ({n}) "
                             f"(got {len(Hp)})")
    return [h(omega) for h in Hp]


def multiple_contact_forces(Z, omega, v, offsets, params: StringParameters, Hp) -> np.ndarray:
    """Contact-force amplitudes of N pantographs [N], shape (N, ...), row i for pantograph i
    at ``x = v t + d_i`` (Eqs. 24-25 and 30 for N points).

    Solves, per harmonic, ``sum_j (-Hp_i delta_ij - H(d_i - d_j)) F_j = Z exp(i Omega d_i / v)``
    where ``H(xi)`` is the moving-frame displacement at ``xi`` from a unit load (Eq. 12:
    H(0) = H11, H(+L) = H12, H(-L) = H21) and ``Z`` the height amplitude at the trailing
    pantograph (d_N = 0). ``Hp`` is one receptance or one per pantograph.
    """
    d = np.asarray(check_offsets(offsets), dtype=float)
    n = d.size
    omega = np.asarray(omega, dtype=float)
    v = np.asarray(v, dtype=float)
    omega, v = np.broadcast_arrays(omega, v)
    p = poles(omega, v, params)
    hp = receptance_values(Hp, omega, n)
    H = {}
    A = np.empty(omega.shape + (n, n), dtype=complex)
    for i in range(n):
        for j in range(n):
            xi = d[i] - d[j]
            if xi not in H:
                H[xi] = residue_sum(p, xi)
            A[..., i, j] = -H[xi] - (hp[i] if i == j else 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        vs = np.where(v > 0, v, 1.0)
        phase = np.where(v[..., None] > 0, np.exp(1j * omega[..., None] * d / vs[..., None]), 1.0)
    rhs = np.asarray(Z, dtype=complex)[..., None] * phase
    F = np.linalg.solve(A, rhs[..., None])[..., 0]
    return np.moveaxis(F, -1, 0)


def double_contact_forces(Z, omega, v, L, params: StringParameters, Hp):
    """Contact-force amplitudes (F1 leading, F2 trailing) of two pantographs [N] (Eqs. 24-25, 30).

    Solves, per harmonic and in closed form (Cramer's rule, broadcast over ``L`` too),
    ``[[-Hp-H11, -H12], [-H21, -Hp-H22]] [F1, F2] = [Z exp(i Omega L / v), Z]``
    where ``Z`` is the height amplitude at the trailing pantograph: the case N = 2 of
    :func:`multiple_contact_forces`.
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
    """Steady contact forces of N pantographs for a periodic height profile.

    Attributes
    ----------
    speed : float
        Train speed [m/s].
    separation : float or None
        L [m] for two pantographs, None otherwise.
    n, omega, Z : ndarray, shape (nh,)
        Harmonic numbers, their frequencies Omega_n = k_n v [rad/s] (Eq. 29) and height
        coefficients at the trailing (or only) pantograph [m].
    F : ndarray, shape (n_pantographs, nh)
        Contact-force amplitudes [N]; row i is pantograph i + 1 (row 0 the single or leading one).
    mean_force : float
        F_m [N], which does not change any harmonic.
    f_max_hz : float
        Frequency limit of the harmonics kept [Hz].
    offsets : tuple of float
        Each pantograph's distance ahead of the trailing one [m] (:mod:`catenary_model.contacts`).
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
    offsets: tuple[float, ...] = (0.0,)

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


def arrangement(separation: float | None = None, offsets=None) -> tuple[float, ...]:
    """The pantographs' offsets ahead of the trailing one [m]: ``offsets`` if given, (L, 0)
    for a ``separation`` L > 0, else one pantograph (0,)."""
    if offsets is not None:
        d = check_offsets(offsets)
        if separation is not None and (len(d) != 2 or d[0] != separation):
            raise ParameterError(f"give either 'separation' or 'offsets', not both (got {separation:g} and "
                                 f"{list(d)})")
        return d
    if separation is not None:
        return (require_positive("separation", separation), 0.0)
    return (0.0,)


def pantograph_labels(n: int) -> tuple[str, ...]:
    """The names of N pantographs' rows: 'single'; 'leading', 'trailing'; 'pantograph i'."""
    if n == 1:
        return ("single",)
    if n == 2:
        return ("leading", "trailing")
    return tuple(f"pantograph {i + 1}" for i in range(n))


def _forces(Z, omega, v, d: tuple, params, Hp) -> np.ndarray:
    """(N, ...) contact-force amplitudes for the offsets ``d``."""
    if len(d) == 1:
        hp = Hp if callable(Hp) else _single(Hp)
        return single_contact_force(Z, omega, v, params, hp)[None]
    return multiple_contact_forces(Z, omega, v, d, params, Hp)


def _single(Hp):
    Hp = list(Hp)
    if len(Hp) != 1:
        raise ParameterError(f"parameter 'Hp' must be one receptance or one per pantograph (1) (got {len(Hp)})")
    return Hp[0]


def steady_contact_forces(profile: HeightProfile, speed: float, params: StringParameters,
                          Hp, separation: float | None = None,
                          mean_force: float = 0.0, f_max_hz: float = 20.0, offsets=None) -> SteadyResult:
    """Steady contact forces for a periodic initial height z0(x) (Eqs. 26-30).

    Parameters
    ----------
    profile : HeightProfile
        z0 over one span; its harmonics n = 1.. with Omega_n < 2 pi f_max are used.
    speed : float
        v [m/s], > 0.
    Hp : callable or sequence of callables
        The pantographs' receptance, or each pantograph's.
    separation : float or None
        L [m] > 0 for two pantographs; None for one (or ``offsets``).
    offsets : sequence of float or None
        N pantographs' distances ahead of the trailing one [m], decreasing, the last 0.
    """
    v = require_positive("speed", speed)
    require_positive("f_max_hz", f_max_hz)
    d = arrangement(separation, offsets)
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
    F = _forces(Z, omega, v, d, params, Hp)
    return SteadyResult(speed=v, separation=d[0] if len(d) == 2 else None, n=n, omega=omega, Z=Z, F=F,
                        mean_force=float(mean_force), f_max_hz=float(f_max_hz), labels=pantograph_labels(len(d)),
                        offsets=d)


def sigma_vs_speed(profile: HeightProfile, speeds, params: StringParameters, Hp,
                   separation: float | None = None, f_max_hz: float = 20.0, offsets=None) -> np.ndarray:
    """sigma of each pantograph for an array of speeds [m/s], in one vectorised evaluation.

    Returns an array of shape (n_pantographs, n_speeds) [N].
    """
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    if np.any(~np.isfinite(speeds)) or np.any(speeds <= 0):
        bad = speeds[~np.isfinite(speeds) | (speeds <= 0)][0]
        raise ParameterError(f"parameter 'speed' must be > 0 m/s (got {bad:g})")
    require_positive("f_max_hz", f_max_hz)
    d = arrangement(separation, offsets)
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
    F = np.where(keep, _forces(Zb, om, v, d, params, Hp), 0.0)
    return np.sqrt(0.5 * np.sum(np.abs(F) ** 2, axis=-1))
