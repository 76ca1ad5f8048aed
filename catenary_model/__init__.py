"""Models of the catenary (numpy/scipy only, no FMI). Three of them, one subpackage each:

- :mod:`catenary_model.analytic` -- the closed-form string models ASM1 and ASM2: roots of the
  dispersion polynomial, receptances, the steady contact forces of N pantographs for a
  height profile, sigma, the interference of each on each and the optimal separations of
  two (the seed paper's Eqs. 2-52);
- :mod:`catenary_model.realization` -- ASM2 in time: its moving-frame receptances fitted as
  rational models with a delay and stepped exactly (:class:`ASM2Realization`);
- :mod:`catenary_model.fe` -- the finite-element catenary: designs, the static initial
  configuration, K and M, k_z, harmonic analyses, HHT-alpha dynamics with slackening
  droppers (:class:`FEDynamics`) and the monolithic solver with the pantographs inside
  (:class:`FEMonolithic`).

The analytic names are re-exported here with the time-stepping and design entry points.
Equation numbers refer to the seed paper. Conventions: pantographs move in +x at speed v,
xi = x - v t, pantograph i runs at x = v t + d_i (:mod:`catenary_model.contacts`: point 1
leads, point N trails at x = v t; two pantographs: point 1 at v t + L), a contact force
F > 0 pushes the wire up.
"""
from pcosim_base.lazy import lazy_exports

_ANALYTIC = ("ASM1Parameters", "ASM2Parameters", "SEED_ASM2", "support_stiffness_from_vertical_stiffness",
             "vertical_stiffness", "critical_speed", "max_mean_contact_force", "kmh_to_ms",
             "dispersion_coefficients", "Poles", "poles", "labelled_poles", "asm1_poles", "displacement", "H11",
             "H12", "H21", "receptances", "ProfileError", "HeightProfile", "harmonic_profile", "harmonic_samples",
             "parse_harmonic", "parse_harmonics", "read_profile", "write_profile", "single_contact_force",
             "double_contact_forces", "multiple_contact_forces", "interference_forces", "interference_matrix",
             "contact_force_std", "SteadyResult", "steady_contact_forces", "sigma_vs_speed", "dynamic_stiffness",
             "wave_receptance_k2", "interference_coefficient", "approximate_trailing_force",
             "optimal_separations", "interference_phases", "wavelength_v0", "fit_density")
_FE = ("CatenaryDesign", "DesignError", "load_design", "InitialConfiguration", "initial_configuration",
       "FEModel", "assemble", "FEDynamics", "FEMonolithic")

#: The public names and the module of each, imported when first used (``import catenary_model``
#: loads neither scipy nor the FE model until one of their names is used).
_EXPORTS = {"InputError": "pcosim_base", "ParameterError": "pcosim_base",
            **{name: f".{name}" for name in ("analytic", "realization", "fe", "contacts")},
            **dict.fromkeys(_ANALYTIC, ".analytic"), **dict.fromkeys(_FE, ".fe"),
            **dict.fromkeys(("check_offsets", "contact_offsets", "parse_offsets"), ".contacts"),
            **dict.fromkeys(("ASM2Realization", "fit_receptance"), ".realization")}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
