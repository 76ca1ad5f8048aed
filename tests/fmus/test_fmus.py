"""The built FMUs through fmpy: validity, units, bundling, state, errors, and the
CatenaryASM2 receptance measured by driving it with harmonic forces."""
import subprocess
import sys
import textwrap
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from tests.helpers.harmonic import hold_factor, lock_in
from fmpy.validation import validate_fmu

import catenary_model as cm

from orchestrator.fmi import FmuError, FmuInstance
from tests.helpers import REPO_ROOT

NAMES = ["Pantograph3Mass", "Pantograph2Mass", "CatenaryASM2"]


@pytest.mark.parametrize("name", NAMES)
def test_valid_with_units_and_structure(fmu_dir, name):
    path = fmu_dir / f"{name}.fmu"
    assert validate_fmu(str(path)) == []
    root = ET.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
    cs = root.find("CoSimulation")
    assert cs.get("needsExecutionTool") == "false" and cs.get("canGetAndSetFMUstate") == "true"
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    for sv in root.find("ModelVariables"):
        assert sv.get("description"), sv.get("name")
        real = sv.find("Real")
        if real is not None and sv.get("name") != "fit_tolerance":
            assert real.get("unit") in units, sv.get("name")
    outs = root.find("ModelStructure").find("Outputs")
    assert all(u.get("dependencies") is not None for u in outs)
    assert root.find("ModelStructure").find("InitialUnknowns") is not None


def test_model_code_is_bundled(fmu_dir):
    """A fresh Python that imports only fmpy runs the FMU on the code inside it.

    (fmpy's simulate_fmu is not used: it unloads the shared library at the end, and
    pythonfmu's library cannot be unloaded from a Python host that goes on running.)"""
    code = textwrap.dedent(f"""
        import sys
        sys.path = [p for p in sys.path if not p.startswith({str(REPO_ROOT)!r})]
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        fn = r'{fmu_dir / "CatenaryASM2.fmu"}'
        md = read_model_description(fn)
        f = FMU2Slave(guid=md.guid, unzipDirectory=extract(fn),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName='x')
        f.instantiate()
        f.setupExperiment(startTime=0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        for k in range(10):
            f.doStep(k * 1e-3, 1e-3)
        f.terminate()
        f.freeInstance()
        import catenary_model, pcosim_base, pcosim_fmus
        print(catenary_model.__file__, pcosim_base.__file__, pcosim_fmus.__file__)
    """)
    env = {"PATH": "/usr/bin:/bin", "PYTHONNOUSERSITE": "1"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd="/tmp", env=env)
    assert out.returncode == 0, out.stderr
    files = out.stdout.split()
    assert len(files) == 3 and all("resources" in f for f in files) and str(REPO_ROOT) not in out.stdout


def _start(fmu_dir, name, params, inputs=None):
    inst = FmuInstance("x", fmu_dir / f"{name}.fmu")
    inst.enter_initialization(0.0)
    inst.set_parameters(params)
    if inputs:
        _, set_ = inst.real_accessor(list(inputs))
        set_(list(inputs.values()))
    inst.exit_initialization()
    return inst


@pytest.mark.parametrize("name,params,inp,outs", [
    ("CatenaryASM2", {"n_pantographs": 2, "L": 200.0, "speed": 300 / 3.6},
     ["F_contact_1", "F_contact_2"], ["z_wire_1", "z_wire_2", "x_1"]),
    ("Pantograph3Mass", {}, ["z_wire"], ["F_contact", "z_head"]),
])
def test_state_save_restore_exact(fmu_dir, name, params, inp, outs):
    inst = _start(fmu_dir, name, params, {"z_wire": 5.3} if name.startswith("Panto") else None)
    get, _ = inst.real_accessor(outs)
    _, set_ = inst.real_accessor(inp)
    rng = np.random.default_rng(2)
    base = 5.3 if name.startswith("Panto") else 150.0
    scale = 0.005 if name.startswith("Panto") else 20.0
    t = 0.0
    for _ in range(300):
        set_(list(base + scale * rng.standard_normal(len(inp))))
        inst.do_step(t, 1e-3)
        t += 1e-3
    s = inst.get_state()
    u = base + scale * rng.standard_normal((200, len(inp)))

    def run(t0):
        out, t = [], t0
        for x in u:
            set_(list(x))
            inst.do_step(t, 1e-3)
            t += 1e-3
            out.append(get())
        return np.array(out)

    a = run(t)
    inst.set_state(s)
    b = run(t)
    inst.free_state(s)
    inst.close()
    assert np.array_equal(a, b)


@pytest.mark.parametrize("name,param,value,message", [
    ("CatenaryASM2", "T", -5.0, "parameter 'T' must be > 0 (got -5)"),
    ("CatenaryASM2", "n_pantographs", 9, "parameter 'n_pantographs' must be in [1, 8] (got 9)"),
    ("CatenaryFE", "n_pantographs", 0, "parameter 'n_pantographs' must be in [1, 8] (got 0)"),
    ("CatenaryASM2", "offsets", "0, 30", "parameter 'offsets' must end with 0, the trailing pantograph's own offset"),
    ("CatenaryFE", "offsets", "30, 0", "parameter 'offsets' must list 1 distances, one per pantograph"),
    ("CatenaryASM2", "offsets", "a, 0", "parameter 'offsets' must be distances [m] separated by commas"),
    ("CatenaryASM2", "z0_harmonics", "7-3", "'z0_harmonics' must be"),
    ("CatenaryASM2", "z0_file", "/no/such/profile.txt", "does not exist"),
    ("Pantograph3Mass", "m[2]", 0.0, "parameter 'm[2]' must be > 0 (got 0)"),
    ("CatenaryASM2", "x_start", float("nan"), "parameter 'x_start' must be a finite number (got nan)"),
    ("CatenaryASM2", "F_mean", float("inf"), "parameter 'F_mean' must be a finite number (got inf)"),
    ("CatenaryFE", "x_start", float("nan"), "parameter 'x_start' must be a finite number (got nan)"),
    ("Pantograph3Mass", "F_static", float("nan"), "parameter 'F_static' must be a finite number (got nan)"),
])
def test_bad_parameter_refused_with_logged_reason(fmu_dir, name, param, value, message):
    inst = FmuInstance("bad", fmu_dir / f"{name}.fmu")
    inst.enter_initialization(0.0)
    inst.set_parameters({param: value})
    with pytest.raises(FmuError) as exc:
        inst.exit_initialization()
    inst.close()
    assert message in str(exc.value) and str(exc.value).startswith("instance 'bad': ")


def test_messages_still_arrive_after_fmpy_simulated_in_the_same_process(fmu_dir):
    """fmpy's native logger proxy keeps one logger per process: a simulation with fmpy's own
    simulate_fmu and a logger of its own makes that logger the one, and an instance made
    afterwards still gets its FMU's messages."""
    from fmpy import simulate_fmu
    simulate_fmu(str(fmu_dir / "Pantograph3Mass.fmu"), stop_time=0.01, output_interval=0.005,
                 logger=lambda *args: None)
    test_bad_parameter_refused_with_logged_reason(fmu_dir, "Pantograph3Mass", "F_static", float("nan"),
                                                  "parameter 'F_static' must be a finite number (got nan)")


def _measure(fmu_dir, vk, L, drive_point, h=1e-3, T=50.0):
    """Drive F_contact_<drive_point> with a multisine (ramped inputs), read w_1, w_2."""
    inst = _start(fmu_dir, "CatenaryASM2", {"n_pantographs": 2, "L": L, "speed": vk / 3.6,
                                             "F_mean": 100.0, "input_interpolation": 1})
    get, _ = inst.real_accessor(["w_1", "w_2"])
    _, set_ = inst.real_accessor(["F_contact_1", "F_contact_2"])
    freqs = np.array([0.5, 1.5, 3.0, 7.0, 10.0, 14.0, 20.0])
    n = int(round(T / h))
    t = np.arange(1, n + 1) * h
    F = 100.0 + 10.0 * np.cos(2 * np.pi * freqs[:, None] * t + np.arange(freqs.size)[:, None]).sum(0)
    w = np.empty((n, 2))
    for k in range(n):
        set_([F[k], 100.0] if drive_point == 1 else [100.0, F[k]])
        inst.do_step(k * h, h)
        w[k] = get()
    inst.close()
    sel = t > 15.0
    drive = 10.0 * np.exp(1j * np.arange(freqs.size)) * hold_factor(2 * np.pi * freqs, h, "foh")
    return freqs, lock_in(t[sel], w[sel, 0], freqs) / drive, lock_in(t[sel], w[sel, 1], freqs) / drive


def _check_receptances(fmu_dir, vk, L):
    v = vk / 3.6
    f, h11, h21 = _measure(fmu_dir, vk, L, 1)
    _, h12, h22 = _measure(fmu_dir, vk, L, 2)
    r11, r12, r21 = cm.receptances(2 * np.pi * f, v, L, cm.SEED_ASM2)
    for got, ref in ((h11, r11), (h22, r11), (h12, r12), (h21, r21)):
        big = np.abs(ref) >= 1e-2 * np.abs(r11)  # couplings below 1 % of H11: absolute check
        assert np.all(np.abs(np.abs(got[big]) / np.abs(ref[big]) - 1) < 0.01)
        assert np.all(np.abs(np.angle(got[big] / ref[big])) < 0.01)
        assert np.all(np.abs(got - ref) < 1e-2 * np.abs(r11))


@pytest.mark.parametrize("L", [pytest.param(25.0, marks=pytest.mark.slow), 200.0])
def test_fmu_receptance_matches_closed_form_300(fmu_dir, L):
    """1 % in magnitude, 0.01 rad in phase, 0.5-20 Hz (measured: ~1e-4)."""
    _check_receptances(fmu_dir, 300.0, L)


@pytest.mark.slow
@pytest.mark.parametrize("vk", [200.0, 250.0, 350.0])
@pytest.mark.parametrize("L", [25.0, 200.0])
def test_fmu_receptance_matches_closed_form_all_speeds(fmu_dir, vk, L):
    _check_receptances(fmu_dir, vk, L)
