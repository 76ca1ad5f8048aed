"""The finite-element catenary.

- :mod:`.design` -- catenary designs: typed SI data loaded from TOML (presets in ``designs/``),
  their installation tolerances (:func:`with_tolerances`), and the size limits of the model
  (:data:`MAX_SPANS`, :data:`MAX_DOFS`);
- :mod:`.elements` -- the Hermite beam element (shape functions, matrices) and the mesh;
- :mod:`.statics` -- the static initial configuration under gravity (dropper lengths, z0),
  with the droppers' length errors;
- :mod:`.assembly` -- K and M about it, and the static vertical stiffness k_z;
- :mod:`.harmonic` -- harmonic responses and the wavelength analysis at v = 0;
- :mod:`.banded` -- the banded Cholesky factor the dynamics solve with;
- :mod:`.hht` -- the HHT-alpha constants, the effective matrix's weights and the predictor update;
- :mod:`.hht_scheme` -- the scheme of a step size (K_eff's factor, its decay window) and the
  step's solves;
- :mod:`.moving_loads` -- the contact points moving along the contact wire: their speed
  limit, loads and wire displacements;
- :mod:`.slack_droppers` -- the droppers' forces and the slack droppers of a step;
- :mod:`.dynamics` -- HHT-alpha stepping with slackening droppers (:class:`FEDynamics`);
- :mod:`.monolithic` -- the catenary and lumped pantographs in one implicit system.
"""
from pcosim_base.lazy import lazy_exports

#: The public names and the module of each, imported when first used (the designs and the
#: mesh limits need neither scipy nor the FE matrices).
_EXPORTS = {
    **dict.fromkeys(("FEModel", "assemble", "span_nodes", "span_stiffness", "vertical_stiffness"), ".assembly"),
    **dict.fromkeys(("DESIGN_DIR", "MAX_DOFS", "MAX_SPANS", "PRESETS", "CatenaryDesign", "DesignError",
                     "Tolerances", "check_size", "design_from_dict", "estimated_dofs", "load_design",
                     "with_tolerances"), ".design"),
    **dict.fromkeys(("ContactLaw", "FEDynamics"), ".dynamics"),
    "HHT_PAPER": ".hht",
    **dict.fromkeys(("DEFAULT_MESH_SIZE", "MESH_SIZE_RANGE", "check_mesh_size"), ".elements"),
    **dict.fromkeys(("contact_field", "dominant_wavelength", "harmonic_response", "windowed_dft"), ".harmonic"),
    "FEMonolithic": ".monolithic",
    **dict.fromkeys(("RECOMMENDED_SPEED_RATIO", "check_speed", "speed_ratio"), ".moving_loads"),
    **dict.fromkeys(("InitialConfiguration", "dropper_length_errors", "initial_configuration"), ".statics"),
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
