"""The native export: what the FMU holds, its model description, the values fixed at export,
bad input at export and at run time, and compilation from its sources alone."""
import json
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from orchestrator.native import COMPILE_FLAGS, export_native
from pcosim_base import InputError
from tests.helpers import REPO_ROOT

from .support import Driver


def _catenary(native_single):
    return next(i.fmu for i in native_single.instances if i.name == "catenary")


def test_native_fmus_validate_and_carry_sources_binary_units_and_structure(native_single, native_pantographs):
    for path in [_catenary(native_single), *native_pantographs.values()]:
        assert validate_fmu(str(path)) == [], path
        md = read_model_description(str(path))
        cs = md.coSimulation
        assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and not cs.needsExecutionTool
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
        ident = cs.modelIdentifier
        assert f"binaries/linux64/{ident}.so" in names or sys.platform != "linux"
        assert {"sources/pcosim_fmi2.c", "sources/pcosim_export.c", "sources/fmi2Functions.h",
                "documentation/index.html", "documentation/export.json"} <= set(names)
        listed = {f for s in md.buildConfigurations[0].sourceFileSets for f in s.sourceFiles}
        assert listed == {n[len("sources/"):] for n in names if n.startswith("sources/") and n.endswith(".c")}
        assert md.unitDefinitions and all(v.unit for v in md.modelVariables if v.name.startswith(("F_", "z_")))
        outputs = [v for v in md.modelVariables if v.causality == "output"]
        assert len(md.outputs) == len(outputs) and len(md.initialUnknowns) == len(outputs)


def test_the_same_variables_as_the_pythonfmu_fmus(fmu_dir, native_single, native_pantographs):
    pairs = [(fmu_dir / "CatenaryASM2.fmu", _catenary(native_single))] + \
        [(fmu_dir / f"{n}.fmu", p) for n, p in native_pantographs.items()]
    for py, nat in pairs:
        a, b = ({v.name: (v.type, v.causality, v.variability, v.unit)
                 for v in read_model_description(str(f)).modelVariables} for f in (py, nat))
        assert a == b, sorted(set(a.items()) ^ set(b.items()))[:5]


def test_the_export_records_what_it_fixed(single_scenario, native_single):
    path = _catenary(native_single)
    params = next(i.parameters for i in single_scenario.instances if i.name == "catenary")
    with zipfile.ZipFile(path) as z:
        md = z.read("modelDescription.xml").decode()
        record = json.loads(z.read("documentation/export.json"))
        index = z.read("documentation/index.html").decode()
    fixed = record["fixed_at_export"]
    assert fixed["speed"] == params["speed"] and fixed["z0_harmonics"] == params["z0_harmonics"]
    assert fixed["n_pantographs"] == 1 and "F_mean" not in fixed and "x_start" not in fixed
    assert '<Fixed name="speed" value="83.33333333333333"/>' in md
    assert "z0_harmonics" in index and record["fits"]["11"]["max_error"] < 1e-3
    # the start values are the exported ones: a master that sets nothing runs the exported line
    starts = {v.name: v.start for v in read_model_description(str(path)).modelVariables}
    assert float(starts["speed"]) == params["speed"] and starts["z0_harmonics"] == params["z0_harmonics"]


def test_a_pantograph_chain_from_a_toml_file(tmp_path, fmu_dir):
    toml = tmp_path / "four_mass.toml"
    toml.write_text('[pantograph]\nname = "a 4-mass chain"\nm = [6.0, 5.0, 5.0, 9.0]\nc = [5.0, 0.0, 30.0, 60.0]\n'
                    'k = [8000.0, 12000.0, 3000.0, 60.0]\nk_h = 50000.0\nF_static = 110.0\n')
    path = export_native(pantograph=toml, out_dir=tmp_path)
    assert path.name == "four_mass.fmu" and validate_fmu(str(path)) == []
    d = Driver(path)
    assert {"m[4]", "k[4]", "c[4]"} <= set(d.vars)
    d.init(inputs={"z_wire": 5.3})
    assert d.reals(["F_contact"])[0] == pytest.approx(110.0, rel=1e-12)  # static contact at the start
    from pantograph_model import PantographDynamics, PantographParameters
    ref = PantographDynamics(PantographParameters.from_toml(toml), z_wire0=5.3)
    for k in range(300):
        z = 5.3 - 0.01 * np.sin(0.02 * k)
        d.step(1e-3, z_wire=z)
        ref.set_inputs((z,))
        want = ref.step(1e-3)
        assert d.reals(["F_contact", "z_head"]) == pytest.approx(want, rel=1e-9, abs=1e-9)
    d.free()


@pytest.mark.parametrize("args,message", [
    (("CatenaryASM2", {"speed": -3.0}), "parameter 'speed' must be > 0 m/s (got -3)"),
    (("CatenaryASM2", {"n_pantographs": 9}), "parameter 'n_pantographs' must be in [1, 8] (got 9)"),
    (("CatenaryASM2", {"speed": "fast"}), "parameter 'speed' must be a Real (got 'fast')"),
    (("CatenaryASM2", {"spede": 80.0}), "unknown parameter(s) ['spede']"),
    (("Pantograph3Mass", {"m[2]": -1.0}), "parameter 'm[2]' must be > 0 (got -1)"),
    (("Pantograph2Mass", {"F_static": 2e4}), "parameter 'F_static' must be in [0, 10000] N (got 20000)"),
    (("Pantograph3Mass", {"input_interpolation": 3}), "parameter 'input_interpolation' must be 0, 1 or 2 (got 3)"),
    (("Catenary", {}), "unknown native FMU 'Catenary'"),
])
def test_bad_parameters_at_export_are_one_line_errors(tmp_path, args, message):
    with pytest.raises(InputError) as info:
        export_native(*args, out_dir=tmp_path)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_bad_parameters_on_the_command_line_exit_2(tmp_path):
    cmd = [sys.executable, "-m", "orchestrator.apps.cli", "build", "--native", "--fmu", "Pantograph3Mass",
           "--set", "Pantograph3Mass.k_h=0", "--dir", str(tmp_path)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO_ROOT)
    assert proc.returncode == 2, proc.stderr
    assert "parameter 'k_h' must be > 0 (got 0)" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("which,params,message", [
    ("catenary", {"speed": 70.0}, "parameter 'speed' was fixed at export to 83.333333333333329 m/s (got 70)"),
    ("catenary", {"z0_harmonics": "7:3.0"}, "parameter 'z0_harmonics' was fixed at export to"),
    ("catenary", {"F_mean": -1.0}, "parameter 'F_mean' must be in [0, 10000] N (got -1)"),
    ("catenary", {"input_interpolation": 5}, "parameter 'input_interpolation' must be 0, 1 or 2 (got 5)"),
    ("pantograph", {"k_h": float("nan")}, "parameter 'k_h' must be a finite number (got nan)"),
    ("pantograph", {"c[3]": -70.0}, "parameter 'c[3]' must be >= 0 (got -70)"),
])
def test_an_invalid_parameter_at_run_time_refuses_initialisation_with_a_logged_message(
        native_single, native_pantographs, which, params, message):
    from fmpy.fmi1 import FMICallException
    path = _catenary(native_single) if which == "catenary" else native_pantographs["Pantograph3Mass"]
    d = Driver(path)
    with pytest.raises(FMICallException) as info:
        d.init(params)
    assert "fmi2ExitInitializationMode" in str(info.value) and info.value.status == 3  # fmi2Error
    assert any(status == 3 and message in text for status, text in d.log), d.log
    with pytest.raises(FMICallException):  # and it stays refused: no step
        d.fmu.doStep(0.0, 1e-3)
    d.fmu.freeInstance()


def test_the_sources_compile_alone_with_fmpy_into_a_fresh_binary_that_runs(tmp_path, native_pantographs):
    """fmpy's source-FMU build (CMake, its own FMI headers, all warnings on) on the unpacked
    sources with the binary removed; the fresh binary steps like the shipped one."""
    if shutil.which("cmake") is None:
        pytest.skip("cmake is not installed")
    from fmpy import extract
    from fmpy.build import build_platform_binary

    src = native_pantographs["Pantograph3Mass"]
    unzip = tmp_path / "unzipped"
    extract(str(src), str(unzip))
    shutil.rmtree(unzip / "binaries")
    build = tmp_path / "build"
    build.mkdir()
    build_platform_binary(unzip, build, all_warnings=True)
    log = subprocess.run(["cmake", "--build", str(build), "--target", "install"], capture_output=True, text=True)
    assert "warning" not in (log.stdout + log.stderr).lower()
    runs = []
    for kw in ({"unzip": str(unzip)}, {}):
        d = Driver(src, **kw)
        d.init(inputs={"z_wire": 5.3})
        for k in range(500):
            d.step(1e-3, z_wire=5.3 + 0.02 * np.sin(0.05 * k))
        runs.append(d.reals(["F_contact", "z_head"]))
        d.free()
    assert np.array_equal(runs[0], runs[1])


def test_the_c_code_compiles_without_warnings_at_wall_wextra(tmp_path, native_single):
    """The export builds with -Wall -Wextra -Wpedantic -Werror (a warning fails it); here
    again from the sources of an exported FMU, also at -O0 and with -std=c99 strictly."""
    unzip = tmp_path / "u"
    with zipfile.ZipFile(_catenary(native_single)) as z:
        z.extractall(unzip)
    assert {"-Wall", "-Wextra", "-Werror", "-std=c99"} <= set(COMPILE_FLAGS)
    for opt in ("-O0", "-O3"):
        cmd = ["cc", "-std=c99", opt, "-Wall", "-Wextra", "-Wpedantic", "-fPIC", "-shared", f"-I{unzip / 'sources'}",
               "-o", str(tmp_path / "x.so"), *map(str, sorted((unzip / "sources").glob("*.c"))), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        assert proc.returncode == 0 and proc.stderr == "", proc.stderr


def test_the_default_export_goes_to_the_cache_keyed_by_its_sources_and_fixed_values(tmp_path, monkeypatch):
    """Without a folder each native FMU goes to $PCOSIM_CACHE/native/<digest>/: another
    fixed value, or sources without a binary, is another folder; the same export is reused."""
    monkeypatch.setenv("PCOSIM_CACHE", str(tmp_path))
    a = export_native("Pantograph2Mass", compile=False)
    b = export_native("Pantograph2Mass", compile=False)
    c = export_native("Pantograph2Mass")
    d = export_native("CatenaryASM2", {"speed": 250 / 3.6}, compile=False)
    e = export_native("CatenaryASM2", {"speed": 300 / 3.6}, compile=False)
    assert a == b and a.stat().st_mtime_ns == b.stat().st_mtime_ns  # reused, not rewritten
    assert len({a.parent, c.parent, d.parent, e.parent}) == 4
    assert all(p.parent.parent == tmp_path / "native" and p.name.endswith(".fmu") for p in (a, c, d, e))


def test_an_export_from_the_same_inputs_is_found_without_fitting_anything(tmp_path, monkeypatch):
    """The second export of the same FMU, parameters and sources is the first one's file,
    found before anything is computed (the export's own work is made to fail); another
    parameter value is another export."""
    import orchestrator.native as native

    monkeypatch.setenv("PCOSIM_CACHE", str(tmp_path))
    first = export_native("CatenaryASM2", {"speed": 250 / 3.6}, compile=False)

    def refuse(*args):
        raise AssertionError("the export was made again")

    monkeypatch.setattr(native, "_prepare", refuse)
    again = export_native("CatenaryASM2", {"speed": 250 / 3.6}, compile=False)
    assert again == first and again.stat().st_mtime_ns == first.stat().st_mtime_ns
    with pytest.raises(AssertionError, match="made again"):
        export_native("CatenaryASM2", {"speed": 260 / 3.6}, compile=False)
    with pytest.raises(AssertionError, match="made again"):
        export_native("CatenaryASM2", {"speed": 250 / 3.6}, compile=False, force=True)


def test_a_step_the_calling_sequence_does_not_allow_is_fmi2error_and_changes_nothing(native_pantographs):
    """FMI 2.0: fmi2DoStep before initialisation, or with a step size that is not > 0, is
    fmi2Error (not fmi2Discard), logged; the instance then steps as if it had not been called."""
    from fmpy.fmi1 import FMICallException
    path = native_pantographs["Pantograph3Mass"]
    d = Driver(path)
    with pytest.raises(FMICallException) as info:
        d.fmu.doStep(0.0, 1e-3)  # before initialisation
    assert info.value.status == 3
    d.fmu.freeInstance()
    runs = []
    for misuse in (False, True):
        d = Driver(path)
        d.init(inputs={"z_wire": 5.3})
        if misuse:
            for h in (0.0, -1e-3, float("nan")):
                with pytest.raises(FMICallException) as info:
                    d.fmu.doStep(0.0, h)
                assert info.value.status == 3
            assert any(s == 3 and "step size must be finite and > 0" in t for s, t in d.log), d.log
        for k in range(50):
            d.step(1e-3, z_wire=5.3 + 0.01 * np.sin(0.1 * k))
        runs.append(d.reals(["F_contact", "z_head"]))
        d.free()
    assert np.array_equal(runs[0], runs[1])


def test_variable_steps_are_declared_only_without_delay_lines(tmp_path, native_single):
    """With one pantograph the catenary takes steps of any size; with two, its delay lines
    (the responses between the pantographs) hold the inputs of equal steps, and the model
    description says so (canHandleVariableCommunicationStepSize = false)."""
    from fmpy import read_model_description

    from orchestrator.native import export_native
    one = read_model_description(str(native_single.instance("catenary").fmu))
    two = read_model_description(str(export_native("CatenaryASM2", {"n_pantographs": 2}, out_dir=tmp_path,
                                                   compile=False)))
    assert one.coSimulation.canHandleVariableCommunicationStepSize
    assert not two.coSimulation.canHandleVariableCommunicationStepSize
