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
from .assembly import FEModel, assemble, span_nodes, span_stiffness, vertical_stiffness
from .design import (DESIGN_DIR, MAX_DOFS, MAX_SPANS, PRESETS, CatenaryDesign, DesignError, Tolerances, check_size,
                     design_from_dict, estimated_dofs, load_design, with_tolerances)
from .dynamics import ContactLaw, FEDynamics
from .hht import HHT_PAPER
from .elements import DEFAULT_MESH_SIZE, MESH_SIZE_RANGE, check_mesh_size
from .harmonic import contact_field, dominant_wavelength, harmonic_response, windowed_dft
from .monolithic import FEMonolithic
from .moving_loads import RECOMMENDED_SPEED_RATIO, check_speed, speed_ratio
from .statics import InitialConfiguration, dropper_length_errors, initial_configuration

__all__ = ["CatenaryDesign", "DesignError", "load_design", "design_from_dict", "PRESETS", "DESIGN_DIR",
           "Tolerances", "with_tolerances", "dropper_length_errors",
           "MAX_SPANS", "MAX_DOFS", "estimated_dofs", "check_size",
           "DEFAULT_MESH_SIZE", "MESH_SIZE_RANGE", "check_mesh_size",
           "InitialConfiguration", "initial_configuration", "FEModel", "assemble", "vertical_stiffness",
           "span_nodes", "span_stiffness",
           "harmonic_response", "contact_field", "windowed_dft", "dominant_wavelength",
           "HHT_PAPER", "ContactLaw", "FEDynamics", "FEMonolithic", "check_speed", "speed_ratio",
           "RECOMMENDED_SPEED_RATIO"]
