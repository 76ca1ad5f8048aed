"""The closed-form string models of the catenary, ASM1 (Eq. 2) and ASM2 (Eq. 7).

Parameters and the paper's relations (:mod:`.parameters`), the dispersion polynomial and its
roots (:mod:`.dispersion`, Eqs. 8-11, 34), the moving-frame displacement and receptances
(:mod:`.receptance`, Eqs. 12, 15-17), the steady contact forces of N pantographs
and sigma (:mod:`.steady`, Eqs. 19-30, 45), the interference of pantographs
(:mod:`.interference`, Eqs. 46-52), the wavelength at v = 0 and the fit of mu
(:mod:`.wavelength`, Eqs. 33-36) and the initial contact-wire height (:mod:`.profile`,
Eqs. 26-27).

Conventions: pantographs move in +x at speed v, xi = x - v t, point 1 leads at
x = v t + L, point 2 trails at x = v t, a contact force F > 0 pushes the wire up.
"""
from .dispersion import Poles, asm1_poles, dispersion_coefficients, labelled_poles, poles
from .interference import (approximate_trailing_force, dynamic_stiffness, interference_coefficient,
                           interference_forces, interference_matrix, interference_phases, optimal_separations,
                           wave_receptance_k2)
from .parameters import (SEED_ASM2, ASM1Parameters, ASM2Parameters, critical_speed, kmh_to_ms,
                         max_mean_contact_force, support_stiffness_from_vertical_stiffness,
                         vertical_stiffness)
from .profile import (HeightProfile, ProfileError, harmonic_profile, harmonic_samples, parse_harmonic, parse_harmonics,
                      read_profile, write_profile)
from .receptance import H11, H12, H21, displacement, receptances
from .steady import (SteadyResult, contact_force_std, double_contact_forces, multiple_contact_forces,
                     sigma_vs_speed, single_contact_force, steady_contact_forces)
from .wavelength import fit_density, wavelength_v0

__all__ = [
    "ASM1Parameters", "ASM2Parameters", "SEED_ASM2",
    "support_stiffness_from_vertical_stiffness", "vertical_stiffness", "critical_speed",
    "max_mean_contact_force", "kmh_to_ms",
    "dispersion_coefficients", "Poles", "poles", "labelled_poles", "asm1_poles",
    "displacement", "H11", "H12", "H21", "receptances",
    "ProfileError", "HeightProfile", "harmonic_profile", "harmonic_samples", "parse_harmonic", "parse_harmonics",
    "read_profile", "write_profile",
    "single_contact_force", "double_contact_forces", "multiple_contact_forces",
    "interference_forces", "interference_matrix", "contact_force_std", "SteadyResult",
    "steady_contact_forces", "sigma_vs_speed",
    "dynamic_stiffness", "wave_receptance_k2", "interference_coefficient",
    "approximate_trailing_force", "optimal_separations", "interference_phases",
    "wavelength_v0", "fit_density",
]
