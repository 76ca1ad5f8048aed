"""FMUs not made here, in pcosim's scenarios: pantographs written with plain pythonfmu and
built with `pythonfmu build` alone (no units, no state save/restore, an execution tool
declared), run in the shipped ASM2 scenario with its `fmu` line changed, against the closed
form for their own receptance (Eqs. 24-30, 45)."""
import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from orchestrator.apps.closed_form import compare
from tests.helpers import build_foreign_fmus
from orchestrator.build import resolve_fmus
from orchestrator.scenario import load_scenario
from pantograph_model import PantographParameters
from orchestrator.shipped import SCENARIO_DIR

FOREIGN = Path(__file__).resolve().parent / "foreign"
SINGLE = SCENARIO_DIR / "asm2_single.toml"
#: the foreign pantographs' own values, as their author states them
THEIR_PANTOGRAPH = PantographParameters(m=(7.2, 15.0), c=(10.0, 90.0), k=(4200.0, 50.0), k_h=50_000.0)
TRANSFORMED = '''connections = [
  { source = "pantograph.F_contact", target = "catenary.F_contact_1", factor = -1.0 },
  { source = "catenary.z_wire_1", target = "pantograph.z_wire", factor = 1000.0 },
]'''


@pytest.fixture(scope="module")
def foreign_fmus(tmp_path_factory):
    """Both foreign FMUs, built exactly as their author would: `pythonfmu build -f SCRIPT`."""
    return build_foreign_fmus(tmp_path_factory.mktemp("foreign"))


def _scenario(tmp_path, fmu: Path, transformed: bool = False) -> Path:
    text = SINGLE.read_text().replace('fmu = "Pantograph3Mass"', f'fmu = "{fmu}"')
    if transformed:  # its wire height in mm, its force on the pantograph (up): the record is the catenary's input
        start = text.index("connections = [")
        old = text[start:text.index("\n]", start) + 2]
        text = text.replace(old, TRANSFORMED).replace('force = "pantograph.F_contact"', 'force = "catenary.F_contact_1"')
    p = tmp_path / "scenario.toml"
    p.write_text(text)
    return p


def _run(scenario: Path, out: Path, *options) -> subprocess.CompletedProcess:
    """`pcosim run` in a process of its own, as a user runs it."""
    return subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "run", str(scenario), "--out", str(out),
                           "--no-progress", *options], capture_output=True, text=True, timeout=600)


def _errors(scenario: Path, out: Path):
    """Largest harmonic amplitude and phase errors (harmonics above 2 % of the largest) and
    the sigma error of the recorded run against the closed form with their receptance."""
    npz = np.load(out / "results.npz")
    res = SimpleNamespace(scenario=load_scenario(scenario), time=npz["time"], data={k: npz[k] for k in npz.files})
    n, got, ref, sig, sig_ref, _ = compare(res, THEIR_PANTOGRAPH)[0]["pantograph"]
    big = np.abs(ref) > 0.02 * np.abs(ref).max()
    return (float(np.max(np.abs(np.abs(got[big]) / np.abs(ref[big]) - 1))),
            float(np.max(np.abs(np.angle(got[big] / ref[big])))), abs(sig / sig_ref - 1))


def test_iterative_coupling_refuses_an_fmu_without_state_in_one_line(foreign_fmus, tmp_path):
    """The shipped scenario as it is (iterative coupling): refused before anything runs,
    naming the instance, the FMU's flag and what works instead."""
    done = _run(_scenario(tmp_path, foreign_fmus / "ForeignPantograph.fmu"), tmp_path / "out")
    assert done.returncode == 2, done.stderr
    err = done.stderr.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    for part in ("instance 'pantograph'", "canGetAndSetFMUstate = false", "'auto'", "'gauss-seidel'"):
        assert part in err


@pytest.mark.slow
def test_auto_coupling_runs_it_and_agrees_with_its_closed_form(foreign_fmus, tmp_path):
    """algorithm 'auto' at 0.4 ms: the catenary iterated around one step of the pantograph
    per communication step. Unit-less variables are taken in the other side's unit, and the
    summary says so. 1 % on the harmonics and sigma, 0.01 rad (measured 0.86 %, 0.0086 rad,
    0.62 %; the pantograph's held input limits it to first order)."""
    scenario = _scenario(tmp_path, foreign_fmus / "ForeignPantograph.fmu")
    done = _run(scenario, tmp_path / "out", "--algorithm", "auto", "--step", "0.0004")
    assert done.returncode == 0, done.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert "cannot save and restore its state" in s["settings"]["coupling"]
    assert any("needsExecutionTool = true" in n for n in s["fmu_notes"])
    assert sorted(s["units"]) == [
        "connection catenary.z_wire_1 -> pantograph.z_wire: the input has no unit; taken to be in 'm'",
        "connection pantograph.F_contact -> catenary.F_contact_1: the output has no unit; taken to be in 'N'"]
    amp, phase, sigma = _errors(scenario, tmp_path / "out")
    assert amp < 0.01 and phase < 0.01 and sigma < 0.01, (amp, phase, sigma)


def test_a_pantograph_with_other_conventions_runs_through_transformations(foreign_fmus, tmp_path):
    """Wire height in mm, the force on the pantograph positive up: the connections carry
    factors 1000 and -1. Gauss-Seidel at 0.2 ms: 1 % on the harmonics and sigma (measured
    0.42 %, 0.31 %; phase 0.011 rad, asked 0.02)."""
    scenario = _scenario(tmp_path, foreign_fmus / "ForeignPantographMmUp.fmu", transformed=True)
    done = _run(scenario, tmp_path / "out", "--algorithm", "gauss-seidel", "--step", "0.0002", "--no-error-estimate")
    assert done.returncode == 0, done.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["transformations"]["catenary.F_contact_1"]["factor"] == -1.0
    assert s["transformations"]["pantograph.z_wire"]["factor"] == 1000.0
    assert s["pantographs"]["pantograph"]["mean"] > 0  # the catenary's input: the contact force
    amp, phase, sigma = _errors(scenario, tmp_path / "out")
    assert amp < 0.01 and phase < 0.02 and sigma < 0.01, (amp, phase, sigma)


NATIVE = FOREIGN / "native_pantograph"


@pytest.fixture(scope="module")
def native_fmu(tmp_path_factory):
    """The C pantograph compiled with the system C compiler against the FMI 2.0 headers fmpy
    ships, and packed with its hand-written modelDescription.xml."""
    import os
    import shutil
    import zipfile

    import fmpy

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler (cc or gcc) on this machine: the native FMU cannot be built")
    out = tmp_path_factory.mktemp("native")
    lib = out / "NativePantograph.so"
    headers = os.path.join(os.path.dirname(fmpy.__file__), "c-code")
    done = subprocess.run([cc, "-shared", "-fPIC", "-O2", "-I", headers, str(NATIVE / "pantograph.c"), "-o", str(lib),
                           "-lm"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    fmu = out / "NativePantograph.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(NATIVE / "modelDescription.xml", "modelDescription.xml")
        z.write(lib, "binaries/linux64/NativePantograph.so")
    return fmu


def test_native_fmu_is_valid(native_fmu):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(native_fmu)) == []


def test_native_fmu_in_mm_runs_iteratively_and_agrees_with_its_closed_form(native_fmu, tmp_path):
    """Its wire height in mm (declared with UnitDefinitions): converted from the catenary's m
    on the connection. It saves its state, so the scenario's iterative coupling runs it; its
    force follows its input at once, so it is read with the end-of-step input. At 2 ms:
    1 % on the harmonics and sigma, 0.01 rad (measured 0.26 %, 0.0026 rad, 0.18 %; second
    order: 1.04 % at 4 ms, 0.063 % at 1 ms)."""
    scenario = _scenario(tmp_path, native_fmu)
    done = _run(scenario, tmp_path / "out", "--step", "0.002")
    assert done.returncode == 0, done.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["settings"]["algorithm"] == "iterative"
    # it gives no step derivatives: the coupling is accelerated by IQN-ILS, and says why
    assert s["settings"]["acceleration"] == "iqn-ils"
    assert "IQN-ILS" in s["settings"]["coupling"] and "instance 'pantograph'" in s["settings"]["coupling"]
    assert s["iterations_per_step"]["unconverged_steps"] == 0
    assert s["units"] == ["connection catenary.z_wire_1 -> pantograph.z_wire: converted from 'm' to 'mm'"]
    amp, phase, sigma = _errors(scenario, tmp_path / "out")
    assert amp < 0.01 and phase < 0.01 and sigma < 0.01, (amp, phase, sigma)


def test_the_jacobian_asked_of_an_fmu_without_step_derivatives_is_refused_in_one_line(native_fmu, tmp_path):
    scenario = _scenario(tmp_path, native_fmu)
    scenario.write_text(scenario.read_text().replace("max_iterations = 20", 'max_iterations = 20\nacceleration = "jacobian"'))
    done = _run(scenario, tmp_path / "out", "--stop-time", "0.1")
    assert done.returncode == 2, done.stderr
    err = done.stderr.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    for part in ("acceleration 'jacobian'", "instance 'pantograph'", "'iqn-ils'"):
        assert part in err


def test_adaptive_steps_are_refused_for_an_fmu_with_a_fixed_step_in_one_line(native_fmu, tmp_path):
    """The native pantograph declared canHandleVariableCommunicationStepSize = false."""
    import zipfile

    fixed = tmp_path / "FixedStepPantograph.fmu"
    with zipfile.ZipFile(native_fmu) as src, zipfile.ZipFile(fixed, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'canHandleVariableCommunicationStepSize="true"',
                                    b'canHandleVariableCommunicationStepSize="false"')
            dst.writestr(item, data)
    scenario = _scenario(tmp_path, fixed)
    done = _run(scenario, tmp_path / "out", "--algorithm", "adaptive", "--stop-time", "0.1")
    assert done.returncode == 2, done.stderr
    err = done.stderr.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    for part in ("instance 'pantograph'", "canHandleVariableCommunicationStepSize = false", "'adaptive'"):
        assert part in err


def test_parameters_of_every_fmi2_type_are_set_with_type_checks(native_fmu, tmp_path):
    """Real, Integer, Boolean, String and Enumeration (by item name or value) from the
    scenario; a value of the wrong type, or no item of the enumeration, is refused in one line."""
    from orchestrator.run import run_scenario
    from pcosim_base import InputError

    sc = load_scenario(_scenario(tmp_path, native_fmu)).with_run(stop_time=0.2, error_estimate=False)
    good = {"pantograph.m1": 7.2, "pantograph.substeps": 20, "pantograph.integrator": "heun",
            "pantograph.clip": True, "pantograph.label": "from a scenario"}
    res = run_scenario(sc.with_parameters(good), progress=False, write_plots=False)
    assert res.outcome.status == "completed"
    res = run_scenario(sc.with_parameters({**good, "pantograph.integrator": 2}), progress=False, write_plots=False)
    assert res.outcome.status == "completed"
    for key, value, message in [("pantograph.integrator", "euler", "must be one of its items ['rk4', 'heun']"),
                                ("pantograph.integrator", 3, "must be one of its items"),
                                ("pantograph.substeps", 2.5, "'substeps' must be an Integer (got 2.5)"),
                                ("pantograph.m1", True, "'m1' must be a Real (got True)")]:
        with pytest.raises(InputError, match=message.replace("[", r"\[").replace("]", r"\]").replace("(", r"\(")
                           .replace(")", r"\)")):
            run_scenario(sc.with_parameters({key: value}), progress=False, write_plots=False)


def test_units_convert_by_their_definitions_or_are_refused():
    from orchestrator.fmi import UnitDefinition
    from orchestrator.scenario import ScenarioError, unit_conversion

    SI = (0,) * 8
    length, force = (0, 1, 0, 0, 0, 0, 0, 0), (1, 1, -2, 0, 0, 0, 0, 0)
    temp = (0, 0, 0, 0, 1, 0, 0, 0)
    ours = {"m": UnitDefinition("m", length), "N": UnitDefinition("N", force), "K": UnitDefinition("K", temp)}
    theirs = {"mm": UnitDefinition("mm", length, 1e-3), "kN": UnitDefinition("kN", force, 1e3),
              "degC": UnitDefinition("degC", temp, 1.0, 273.15), "1": UnitDefinition("1", SI)}
    f, o, note = unit_conversion("m", "mm", ours, theirs, "c")
    assert (f, o) == pytest.approx((1000.0, 0.0)) and "converted from 'm' to 'mm'" in note
    assert unit_conversion("kN", "N", theirs, ours, "c")[:2] == pytest.approx((1000.0, 0.0))
    f, o, _ = unit_conversion("degC", "K", theirs, ours, "c")
    assert f * 20.0 + o == pytest.approx(293.15)
    assert unit_conversion("", "N", {}, ours, "c")[2] == "c: the output has no unit; taken to be in 'N'"
    assert unit_conversion("N", "N", ours, ours, "c") == (1.0, 0.0, "")
    with pytest.raises(ScenarioError, match=r"c: units differ \('m' -> 'N'\): they measure different quantities"):
        unit_conversion("m", "N", ours, ours, "c")
    with pytest.raises(ScenarioError, match=r"units differ \('m' -> 'in'\) and 'in' is not in its FMU's UnitDefinitions"):
        unit_conversion("m", "in", ours, theirs, "c")


@pytest.mark.parametrize("connection,message", [
    ('{ source = "pantograph.F_contact", target = "catenary.F_contact_1", factor = 0.0 }', "'factor' must not be 0"),
    ('{ source = "pantograph.F_contact", target = "catenary.F_contact_1", factor = "x" }', "'factor' must be a finite"),
    ('{ source = "pantograph.F_contact", target = "catenary.F_contact_1", gain = 2.0 }', "unknown key(s) ['gain']"),
    ('{ source = "pantograph.F_contact" }', "needs 'source' and 'target'"),
])
def test_bad_transformations_are_refused(tmp_path, connection, message):
    from orchestrator.scenario import ScenarioError

    text = SINGLE.read_text().replace('["pantograph.F_contact", "catenary.F_contact_1"]', connection)
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    assert message in str(exc.value)


def test_an_fmu_instantiable_once_per_process_is_refused_a_second_time(tmp_path):
    """Built with `pythonfmu build --only-one-per-process`: two instances in one scenario are
    refused by the validation, and a second instance in the same process by the master."""
    from orchestrator.fmi import FmuInstance, FmuRefusedError
    from orchestrator.scenario import ScenarioError

    done = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(FOREIGN / "foreign_pantograph.py"),
                           "-d", str(tmp_path), "--only-one-per-process"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    fmu = tmp_path / "ForeignPantograph.fmu"
    double = (SCENARIO_DIR / "asm2_double.toml").read_text().replace('fmu = "Pantograph3Mass"', f'fmu = "{fmu}"')
    p = tmp_path / "double.toml"
    p.write_text(double)
    sc = load_scenario(p)
    with pytest.raises(ScenarioError, match="can be instantiated only once per process"):
        sc.validate(resolve_fmus(sc))
    first = FmuInstance("one", fmu)
    with pytest.raises(FmuRefusedError, match="has been already"):
        FmuInstance("two", fmu)
    first.close()
