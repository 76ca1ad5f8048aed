"""pcosim's systems in other masters through SSP: the archives `pcosim export` writes, loaded
by libcosim's own SSP loader (libcosimpy) and run there, against our Jacobi at the same step.

libcosim's fixed-step algorithm is a Jacobi scheme that exchanges the connected values in
initialisation as our master does (see test_libcosim.py): the contact forces must agree to
1e-9 of the largest (round-off of its step size given as a difference of doubles; measured
about 1e-13 relative)."""
import importlib
import numpy as np
import pytest

libcosimpy = pytest.importorskip("libcosimpy", reason="libcosimpy (Open Simulation Platform) is not installed")

from libcosimpy.CosimEnums import CosimVariableType  # noqa: E402
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy._internal import get_last_error_message  # noqa: E402

from orchestrator.build import resolve_fmus  # noqa: E402
from tests.helpers import ecos_run  # noqa: E402
from orchestrator.run import run_scenario  # noqa: E402
from orchestrator.scenario import load_scenario  # noqa: E402
from orchestrator.ssp import export_ssp  # noqa: E402
from orchestrator.shipped import SCENARIO_DIR

STEP, STEP_NS, N = 1e-3, 1_000_000, 3000


def _libcosim(ssp, refs):
    """Run the archive in libcosim for N steps; the samples of ``refs`` at steps 1..N."""
    log_output_level(CosimLogLevel.WARNING)
    exe = CosimExecution.from_ssp_file(str(ssp), step_size=STEP_NS)
    assert exe is not None, get_last_error_message()
    index = {(i.name.decode() if isinstance(i.name, bytes) else i.name): i.index for i in exe.slave_infos()}
    refs_vr = {}
    for ref in refs:
        inst, var = ref.split(".", 1)
        vr = {v.name.decode(): v.reference for v in exe.slave_variables(index[inst])}[var]
        refs_vr[ref] = (index[inst], vr)
    obs = CosimObserver.create_time_series(buffer_size=N + 16)
    assert exe.add_observer(obs)
    for i, vr in refs_vr.values():
        assert obs.start_time_series(i, vr, CosimVariableType.REAL)
    assert exe.simulate_until(N * STEP_NS), get_last_error_message()
    out = {}
    for ref, (i, vr) in refs_vr.items():
        _, steps, values = obs.time_series_real_samples(i, vr, from_step=1, sample_count=N)
        assert list(steps) == list(range(1, N + 1))
        out[ref] = np.array(values)
    del exe
    return out


@pytest.mark.parametrize("name", ["asm2_single", "asm2_double"])
def test_libcosim_runs_the_exported_archive_as_our_jacobi_does(tmp_path, fmu_dir, name):
    sc = load_scenario(SCENARIO_DIR / f"{name}.toml").with_run(algorithm="jacobi", step=STEP,
                                                                            stop_time=N * STEP, error_estimate=False)
    ssp = export_ssp(sc, tmp_path / f"{name}.ssp", paths=resolve_fmus(sc, fmu_dir))
    ours = run_scenario(sc, build_dir=fmu_dir, progress=False, write_plots=False)
    refs = [r.force for r in sc.pantographs]
    theirs = _libcosim(ssp, refs)
    for ref in refs:
        a, b = ours.data[ref][1:], theirs[ref]
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(a)), (ref, np.max(np.abs(a - b)))
        assert np.ptp(a) > 10.0  # the force really varies (the parameters reached the FMUs)


@pytest.mark.parametrize("name", ["asm2_single", pytest.param("asm2_double", marks=pytest.mark.slow)])
def test_fmpy_simulate_ssp_runs_the_exported_archive_and_agrees_with_the_closed_form(tmp_path, fmu_dir, name):
    """fmpy's simulate_ssp on the exported asm2_single archive. Its scheme differs from ours in
    three ways, so it is compared with the closed form, not with our runs: it sets no
    parameters from the archive's bindings (they are read here with fmpy's own read_ssv and
    handed over, prefixed with the component) and no String parameter at all (the catenary
    keeps its default height profile, 7:3.0,8:2.5); it exchanges no values in
    initialisation (every connector starts at 0, so the pantograph's first step sees a wire at
    0 m and leaves it: a start-up transient); and it steps every FMU from the values of the
    previous step (Jacobi). At 0.2 ms, evaluated after 10 s: 1 % on the harmonics and sigma,
    0.01 rad (measured 0.25 %, 0.0071 rad, -0.13 %)."""
    from dataclasses import replace
    from types import SimpleNamespace

    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssd, read_ssv

    from orchestrator.apps.closed_form import compare

    sc = load_scenario(SCENARIO_DIR / f"{name}.toml").with_run(stop_time=25.0)
    ssp = export_ssp(sc, tmp_path / f"{name}.ssp", paths=resolve_fmus(sc, fmu_dir))
    params = []
    for comp in read_ssd(str(ssp)).system.elements:
        for binding in comp.parameterBindings:
            for p in read_ssv(str(ssp), binding.source).parameters:
                if p.type != "String":  # fmpy cannot set String parameters
                    params.append(SimpleNamespace(name=f"{comp.name}.{p.name}", value=float(p.value)))
    assert len(params) == sum(len(i.parameters) for i in sc.instances) - 1  # all but z0_harmonics
    h = 2e-4
    r = simulate_ssp(str(ssp), stop_time=25.0, step_size=h, parameter_set=SimpleNamespace(parameters=params))
    catenary = next(i for i in sc.instances if i.name == "catenary")
    ran = replace(sc, instances=tuple(replace(i, parameters={**i.parameters, "z0_harmonics": "7:3.0,8:2.5"})
                                      if i is catenary else i for i in sc.instances))
    refs = {x for role in sc.pantographs for x in (role.force, role.position)}
    res = SimpleNamespace(scenario=ran, time=r["time"] + h,  # fmpy's row k: the outputs after step k + 1
                          data={x: r[x] for x in refs})
    for role in sc.pantographs:
        n, got, ref, sig, sig_ref, _ = compare(res, None, t_start=10.0)[0][role.name]
        big = np.abs(ref) > 0.02 * np.abs(ref).max()
        assert np.max(np.abs(np.abs(got[big]) / np.abs(ref[big]) - 1)) < 0.01, role.name
        assert np.max(np.abs(np.angle(got[big] / ref[big]))) < 0.01, role.name
        assert abs(sig / sig_ref - 1) < 0.01, role.name
        assert r[role.force][1] == 0.0  # the start-up transient: contact lost at once


@pytest.mark.parametrize("name,h", [("asm2_single", 5e-4), pytest.param("asm2_double", 5e-4, marks=pytest.mark.slow)])
def test_ecos_runs_the_exported_archive_and_agrees_with_the_closed_form(tmp_path, fmu_dir, name, h):
    """Ecos (ecospy) on the exported archives. It applies none of the archive's parameter
    sets (a changed F_mean stays at the FMU's default): the Real and Integer parameters are
    set here through Ecos's own API before it initialises, z0_harmonics (a String) is left at
    the FMU's default profile (harmonics 7 and 8).
    Its fixed-step scheme is not ours (its first step already moves the force), so it is
    compared with the closed form of what it ran: at 0.5 ms, after 10 s, 1 % on the harmonics
    and sigma of every pantograph (measured 0.63 % for one; with the scenario's profile, up to
    19 Hz, about 3 % at 0.5 ms: first order). Two pantographs in the slow set. Needs the
    Debian package libtbb12 (.ci/run installs it)."""
    from types import SimpleNamespace

    try:
        importlib.import_module("ecospy")
    except (ImportError, OSError) as exc:  # OSError: libtbb.so.12 missing
        pytest.skip(f"Ecos (ecospy) cannot be loaded here: {exc}")
    from orchestrator.apps.closed_form import compare

    sc = load_scenario(SCENARIO_DIR / f"{name}.toml").with_run(stop_time=25.0)
    ssp = export_ssp(sc, tmp_path / f"{name}.ssp", paths=resolve_fmus(sc, fmu_dir))
    n = round(25.0 / h)
    refs = sorted({x for role in sc.pantographs for x in (role.force, role.position)})
    data = ecos_run(ssp, sc, refs + ["catenary.speed"], h, n)
    assert data["catenary.speed"][0] == pytest.approx(300 / 3.6)
    ran = sc.with_parameters({"catenary.z0_harmonics": "7:3.0,8:2.5"})  # the FMU's default: not set
    res = SimpleNamespace(scenario=ran, time=h * np.arange(n + 1), data={r: data[r] for r in refs})
    for role in sc.pantographs:
        _, got, ref, sig, sig_ref, _ = compare(res, None, t_start=10.0)[0][role.name]
        big = np.abs(ref) > 0.02 * np.abs(ref).max()
        assert np.max(np.abs(np.abs(got[big]) / np.abs(ref[big]) - 1)) < 0.01, role.name
        assert abs(sig / sig_ref - 1) < 0.01, role.name
        assert np.max(np.abs(np.angle(got[big] / ref[big]))) < 0.1, role.name
