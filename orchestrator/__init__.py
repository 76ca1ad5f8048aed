"""The co-simulation master on fmpy, and the applications built on it.

The master, in roles as in libcosim:

- :mod:`.scenario` -- scenarios as data: TOML -> :class:`Scenario`, checked against the FMUs;
- :mod:`.build` -- pcosim's FMUs built with pythonfmu, and the FMU files of a scenario;
- :mod:`.fmi` -- one FMI 2.0 co-simulation instance, fast real I/O, its errors;
- :mod:`.execution` -- the instances, their connections and integer time; the run loop;
- :mod:`.ticks` -- integer time: ticks of 1 ns, seconds converted to them;
- :mod:`.algorithms` -- Jacobi, Gauss-Seidel, iterative, auto and adaptive coupling, a module each;
- :mod:`.observers` -- the recorder and the progress bar;
- :mod:`.stats` -- EN 50317 statistics of a contact-force record;
- :mod:`.plots` -- the plotting set-up and the run's figure;
- :mod:`.run` -- a scenario end to end (:func:`run_scenario`);
- :mod:`.ssp` -- scenarios as SSP 1.0 archives, written and read, for other masters.

The applications are in :mod:`orchestrator.apps`: the ``pcosim`` command line, the analytic
demo, the static FE analyses and the seed paper's figures.
"""
import importlib

#: The public names and the module of each; imported when first used, so that a command
#: loads only what it needs (the FMI libraries, scipy.signal, ...).
_EXPORTS = {
    "Scenario": "scenario", "ScenarioError": "scenario", "load_scenario": "scenario",
    "parse_scenario": "scenario", "FMU_SPECS": "build", "build_fmus": "build", "resolve_fmus": "build",
    "FmuError": "fmi", "FmuRefusedError": "fmi", "FmuInstance": "fmi", "Execution": "execution",
    "RunOutcome": "execution", "simulate": "execution", "ALGORITHMS": "algorithms", "Jacobi": "algorithms",
    "GaussSeidel": "algorithms", "Iterative": "algorithms", "make_algorithm": "algorithms",
    "Recorder": "observers", "ProgressBar": "observers", "RunResult": "run", "run_scenario": "run",
    "Auto": "algorithms", "Interrupts": "execution", "Coupling": "scenario", "export_ssp": "ssp",
    "load_ssp": "ssp", "load_system": "ssp",
}
__all__ = list(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")
    return getattr(importlib.import_module(f".{module}", __name__), name)
