"""pcosim's co-simulation master on fmpy, and the applications built on it.

The names here are what a script needs; everything else stays in its module::

    import orchestrator as pc

    sc = pc.load_scenario("asm2_single")                  # a shipped name, or a TOML file
    sc = sc.with_parameters({"catenary.speed": 250 / 3.6}).with_run(stop_time=12.0)
    res = pc.run_scenario(sc, out_dir="results/run")      # builds the FMUs into the cache
    res.statistics["pantograph"]["std"]                   # EN 50317 figures per pantograph
    res.time, res.data["pantograph.F_contact"]            # the record
    pc.export_ssp(sc, "system.ssp")                       # for other masters; pc.load_ssp back
    pc.run_study("asm2_speed_sweep", "results/sweep", jobs=2)

The master, in roles as in libcosim:

- :mod:`.scenario` -- scenarios as data: TOML -> :class:`Scenario`, checked against the FMUs
  (:mod:`.scenario_elements`, :mod:`.scenario_model`, :mod:`.units`); :mod:`.shipped` -- the
  scenarios and studies that ship with pcosim, found by name;
- :mod:`.build` -- pcosim's FMUs built with pythonfmu into the user's cache (:mod:`.cache`),
  and the FMU files of a scenario; :mod:`.native` -- the native FMUs' export;
- :mod:`.fmi` -- one FMI 2.0 co-simulation instance, fast real I/O, its errors;
- :mod:`.execution` -- the instances, their connections and integer time (:mod:`.ticks`);
  the run loop;
- :mod:`.algorithms` -- Jacobi, Gauss-Seidel, iterative, auto and adaptive coupling;
- :mod:`.observers` -- the recorder and the progress bar;
- :mod:`.stats` -- EN 50317 statistics of a contact-force record;
- :mod:`.plots` -- the plotting set-up and the run's figure;
- :mod:`.run` -- a scenario end to end (:func:`run_scenario`);
- :mod:`.ssp` -- scenarios as SSP 1.0 archives, written and read, for other masters;
- :mod:`.study` -- sweeps and Monte Carlo studies on local processes or Dask;
- :mod:`.evaluation` -- a run against the models' closed forms.

The applications are in :mod:`orchestrator.apps`: the ``pcosim`` command line, the analytic
demo, the static FE analyses and the seed paper's figures.
"""
import importlib

#: The public names and the module of each; imported when first used, so that a script or a
#: command loads only what it needs (the FMI libraries, scipy, matplotlib, ...).
_EXPORTS = {
    "InputError": "pcosim_base",
    "Scenario": ".scenario", "ScenarioError": ".scenario", "load_scenario": ".scenario",
    "RunResult": ".run", "run_scenario": ".run",
    "StudyResult": ".study", "load_study": ".study", "run_study": ".study",
    "export_ssp": ".ssp", "load_ssp": ".ssp",
}
__all__ = list(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")
    return getattr(importlib.import_module(module, __name__), name)


def __dir__():
    return sorted(set(globals()) | set(__all__))
