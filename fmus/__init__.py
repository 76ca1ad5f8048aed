"""pcosim's FMUs (installed as ``pcosim_fmus``): the pythonfmu FMU scripts, the modules every
one of them bundles, and the C sources of the native FMUs (``native/``).

The scripts, one FMU class each, register variables and delegate to the models
(``catenary_model``, ``pantograph_model``); their file names are unique because pythonfmu
imports each script by its file name in the host's Python:

- :mod:`.pcosim_pantograph3mass` -- ``Pantograph3Mass``, the paper's 3-mass pantograph;
- :mod:`.pcosim_pantograph2mass` -- ``Pantograph2Mass``, a 2-mass pantograph, a drop-in;
- :mod:`.pcosim_catenary_asm2` -- ``CatenaryASM2``, the ASM2 string for 1 to 8 pantographs;
- :mod:`.pcosim_catenary_fe` -- ``CatenaryFE``, the finite-element catenary.

What they share, bundled into each FMU with this package:

- :mod:`.wrapper` -- the work-arounds for pythonfmu 0.7's native wrapper;
- :mod:`.states` -- the FMI states of an instance and the refusal of a call;
- :mod:`.variables` -- variable tables, Real I/O by value reference, state snapshots;
- :mod:`.call_rules` -- the FMI call rules around every entry point (:class:`StateAndRealIO`);
- :mod:`.catenary_ports` -- the contact-point interface every catenary FMU has;
- :mod:`.lumped` -- the base class of the lumped-pantograph FMUs.

Importing this package imports none of them (nor pythonfmu).
"""
from pathlib import Path

__all__ = ["PACKAGE_DIR", "NATIVE_DIR", "SCRIPTS", "FIT_STORE_ENV", "use_the_fit_store_named"]

#: This package's folder (installed or in a checkout): the scripts and shared modules.
PACKAGE_DIR = Path(__file__).resolve().parent

#: The C sources of the native FMUs.
NATIVE_DIR = PACKAGE_DIR / "native"

#: {FMU (model identifier): its script's file name}
SCRIPTS = {"Pantograph3Mass": "pcosim_pantograph3mass.py", "Pantograph2Mass": "pcosim_pantograph2mass.py",
           "CatenaryASM2": "pcosim_catenary_asm2.py", "CatenaryFE": "pcosim_catenary_fe.py"}

#: The environment variable naming a folder where ``CatenaryASM2`` keeps its receptance fits
#: (:func:`catenary_model.realization.use_fit_store`), so that another instance, in any
#: process, with the same parameters reads its fit instead of fitting again; unset or empty:
#: each process fits for itself. pcosim's commands set it to the cache's ``fits`` folder.
FIT_STORE_ENV = "PCOSIM_FIT_STORE"


def use_the_fit_store_named() -> None:
    """Keep this process's receptance fits in the folder :data:`FIT_STORE_ENV` names, if any."""
    import os

    from catenary_model.realization import use_fit_store
    use_fit_store(os.environ.get(FIT_STORE_ENV, "").strip() or None)
