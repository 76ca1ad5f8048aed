"""The co-simulation master on fmpy, and the applications built on it.

The master, in roles as in libcosim:

- :mod:`.scenario` -- scenarios as data: TOML -> :class:`Scenario`, checked against the FMUs;
- :mod:`.build` -- pcosim's FMUs built with pythonfmu, and the FMU files of a scenario;
- :mod:`.fmi` -- one FMI 2.0 co-simulation instance, fast real I/O, its errors;
- :mod:`.execution` -- the instances, their connections and integer time; the run loop;
- :mod:`.algorithms` -- Jacobi, Gauss-Seidel and iterative coupling;
- :mod:`.observers` -- the recorder and the progress bar;
- :mod:`.stats` -- EN 50317 statistics of a contact-force record;
- :mod:`.plots` -- the plotting set-up and the run's figure;
- :mod:`.run` -- a scenario end to end (:func:`run_scenario`).

The applications are in :mod:`orchestrator.apps`: the ``pcosim`` command line, the analytic
demo, the static FE analyses and the seed paper's figures.
"""
from .algorithms import ALGORITHMS, GaussSeidel, Iterative, Jacobi, make_algorithm
from .build import FMU_SPECS, build_fmus, resolve_fmus
from .execution import Execution, RunOutcome, simulate
from .fmi import FmuError, FmuInstance, FmuRefusedError
from .observers import ProgressBar, Recorder
from .run import RunResult, run_scenario
from .scenario import Scenario, ScenarioError, load_scenario, parse_scenario

__all__ = ["Scenario", "ScenarioError", "load_scenario", "parse_scenario", "FMU_SPECS", "build_fmus",
           "resolve_fmus", "FmuError", "FmuRefusedError", "FmuInstance", "Execution", "RunOutcome",
           "simulate", "ALGORITHMS", "Jacobi", "GaussSeidel", "Iterative", "make_algorithm", "Recorder",
           "ProgressBar", "RunResult", "run_scenario"]
