"""Interference of pantographs: for N, of each on each; for two, the optimal separations
and the phase budget (paper Eqs. 46-52).

With H12 = 0 and the strongly damped k3 wave dropped, the trailing pantograph's force is
``F2 ~ Kp Z (1 - C2 exp(i L (Omega/v + k2)))`` with ``Kp = -1/(Hp + H11)`` (Eqs. 43-44) and
``C2 = i / ((Hp + H11) lam (k2 - k1)(k2 - k3))`` (Eq. 47).
"""
from __future__ import annotations

import numpy as np

from pcosim_base import require_positive
from ..contacts import check_offsets
from .dispersion import StringParameters, dispersion_coefficients, labelled_poles, poles
from .receptance import H11 as _H11
from .receptance import residue_sum
from .steady import Receptance, SteadyResult, contact_force_std, receptance_values

__all__ = [
    "dynamic_stiffness",
    "wave_receptance_k2",
    "interference_coefficient",
    "approximate_trailing_force",
    "optimal_separations",
    "interference_phases",
    "interference_forces",
    "interference_matrix",
]


def dynamic_stiffness(omega, v, params: StringParameters, Hp: Receptance):
    """Kp(Omega) = -1/(Hp + H11): single-pantograph force per unit height amplitude [N/m] (Eq. 44)."""
    omega = np.asarray(omega, dtype=float)
    return -1.0 / (Hp(omega) + _H11(omega, v, params))


def wave_receptance_k2(omega, v, params: StringParameters):
    """H_w^{k2} = i / (lam (k2 - k1)(k2 - k3)): the k2 wave behind a unit load [m/N] (Eq. 51)."""
    lam = dispersion_coefficients(omega, v, params)[0]
    k1, k2, k3 = labelled_poles(omega, v, params)
    return 1j / (lam * (k2 - k1) * (k2 - k3)), k2


def interference_coefficient(omega, v, params: StringParameters, Hp: Receptance):
    """C2 of Eq. 47 and the pole k2 it goes with."""
    Hw, k2 = wave_receptance_k2(omega, v, params)
    return -dynamic_stiffness(omega, v, params, Hp) * Hw, k2


def approximate_trailing_force(Z, omega, v, L, params: StringParameters, Hp: Receptance):
    """Approximate trailing contact-force amplitude of Eq. 46 [N], broadcast over L [m]."""
    C2, k2 = interference_coefficient(omega, v, params, Hp)
    Kp = dynamic_stiffness(omega, v, params, Hp)
    L = np.asarray(L, dtype=float)
    return Kp * Z * (1.0 - C2 * np.exp(1j * L * (omega / v + k2)))


def optimal_separations(omega: float, v: float, params: StringParameters, Hp: Receptance,
                        L_max: float = 100.0) -> np.ndarray:
    """L_min = (2 pi n - arg C2) / (Omega/v + Re k2), n = 0, 1, ..., the positive ones up to L_max (Eq. 49)."""
    require_positive("omega", omega)
    require_positive("v", v)
    C2, k2 = interference_coefficient(omega, v, params, Hp)
    q = omega / v + float(np.real(k2))
    if q <= 0:
        return np.array([])
    a = float(np.angle(C2))
    n0 = int(np.ceil(a / (2 * np.pi)))  # smallest n giving L >= 0
    L = (2 * np.pi * np.arange(n0, n0 + int(L_max * q / (2 * np.pi)) + 2) - a) / q
    return L[(L >= 0) & (L <= L_max)]


def interference_phases(omega: float, v: float, L, params: StringParameters, Hp: Receptance) -> dict:
    """The phase budget of Table 2 (Eqs. 50-52), with the leading single-operation force as reference.

    Returns a dict of phases [rad] and ``eq52_mismatch``: the phase of the interference force
    minus that of the trailing single-operation force, minus pi, wrapped to (-pi, pi]; it is
    zero at the optimal separations.
    """
    Hw, k2 = wave_receptance_k2(omega, v, params)
    Kp = dynamic_stiffness(omega, v, params, Hp)
    L = np.asarray(L, dtype=float)
    k2R = float(np.real(k2))
    phi_w1 = float(np.angle(Hw))
    phi_w2 = phi_w1 + k2R * L
    phi_F21 = phi_w2 + float(np.angle(Kp))
    phi_F2_single = -omega * L / v
    mismatch = np.angle(np.exp(1j * (phi_F21 - phi_F2_single - np.pi)))
    return {
        "cf_single_leading": 0.0,
        "cf_single_trailing": phi_F2_single,
        "wave_at_leading": phi_w1,
        "wave_at_trailing": phi_w2,
        "interference_force_trailing": phi_F21,
        "eq52_mismatch": mismatch,
    }


def interference_forces(F, omega, v, offsets, params: StringParameters, Hp) -> np.ndarray:
    """I[i, j] = Kp_i H(d_i - d_j) F_j [N], shape (N, N, nh): the part of pantograph i's force
    that pantograph j's wave makes (0 for i = j), with Kp_i = -1/(Hp_i + H11) (Eq. 44) and F
    the coupled forces (N, nh). Row i of Eqs. 24-25 for N points reads
    ``F_i = Kp_i Z_i + sum_j I[i, j]``: the single-operation force and the interferences."""
    d = np.asarray(check_offsets(offsets), dtype=float)
    F = np.asarray(F, dtype=complex)
    omega = np.asarray(omega, dtype=float)
    p = poles(omega, v, params)
    h11 = residue_sum(p, 0.0)
    kp = [-1.0 / (h + h11) for h in receptance_values(Hp, omega, d.size)]
    out = np.zeros((d.size, d.size) + omega.shape, dtype=complex)
    for i in range(d.size):
        for j in range(d.size):
            if i != j:
                out[i, j] = kp[i] * residue_sum(p, d[i] - d[j]) * F[j]
    return out


def interference_matrix(result: SteadyResult, params: StringParameters, Hp) -> dict:
    """The interference of each pantograph on each for a steady result: sigma [N] of the
    force pantograph j's wave makes at pantograph i (``interference_forces``), and as a share
    of pantograph i's single-operation sigma [%] (Eq. 45 on Kp_i Z_i)."""
    I = interference_forces(result.F, result.omega, result.speed, result.offsets, params, Hp)
    om, v = result.omega, result.speed
    d = np.asarray(result.offsets)
    p = poles(om, v, params)
    h11 = residue_sum(p, 0.0)
    single = np.array([-1.0 / (h + h11) * result.Z * np.exp(1j * om * di / v)
                       for h, di in zip(receptance_values(Hp, om, d.size), d)])
    s_single = contact_force_std(single, om, result.f_max_hz)
    s_int = contact_force_std(I, om, result.f_max_hz)
    return {"labels": list(result.labels), "offsets_m": [float(x) for x in d],
            "sigma_single_N": s_single.tolist(), "sigma_coupled_N": result.sigma.tolist(),
            "sigma_interference_N": s_int.tolist(),
            "interference_pct_of_single": (100.0 * s_int / s_single[:, None]).tolist()}
