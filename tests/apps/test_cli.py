"""The pcosim command line: JSON outputs, the demo, and bad input (one line, exit 2)."""
import json
import subprocess
import sys

import numpy as np
import pytest

import catenary_model as cm
from orchestrator.apps.cli import main
from pantograph_model import LumpedPantograph


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_receptance_json(capsys):
    code, out, _ = run(capsys, "analytic", "receptance", "--speed-kmh", "300", "--freq-hz", "10",
                       "--separation-m", "25", "--json")
    assert code == 0
    d = json.loads(out)
    assert set(d) >= {"poles", "H11", "H12", "H21"}
    h = cm.receptances(2 * np.pi * 10, 300 / 3.6, 25.0, cm.SEED_ASM2)
    for key, ref in zip(("H11", "H12", "H21"), h):
        assert complex(*d[key]) == pytest.approx(complex(ref), rel=1e-14)
    assert len(d["poles"]) == 3 and sum(p[1] < 0 for p in d["poles"]) == 1


def test_receptance_custom_parameters_and_v0(capsys):
    code, out, _ = run(capsys, "analytic", "receptance", "--speed-kmh", "0", "--freq-hz", "0",
                       "--separation-m", "0", "--tension", "20000", "--support-stiffness", "40", "--json")
    d = json.loads(out)
    assert len(d["poles"]) == 2
    assert complex(*d["H11"]) == pytest.approx(1 / (2 * np.sqrt(40 * 20000)), rel=1e-13)


def test_steady_json_single_and_double(tmp_path, capsys):
    prof = cm.harmonic_profile(65.0, {7: 3e-3, 8: 2e-3j, 2: 0.5e-3}, mean=5.3, samples=260)
    path = cm.write_profile(tmp_path / "z0.txt", prof)
    code, out, _ = run(capsys, "analytic", "steady", "--speed-kmh", "250", "--profile", str(path), "--json")
    d = json.loads(out)
    ref = cm.steady_contact_forces(prof, 250 / 3.6, cm.SEED_ASM2, LumpedPantograph())
    assert d["statistics"][0]["std"] == pytest.approx(ref.sigma[0], rel=1e-12)
    assert d["mean_force_N"] == pytest.approx(0.00097 * 250**2 + 70)
    code, out, _ = run(capsys, "analytic", "steady", "--speed-kmh", "250", "--profile", str(path),
                       "--pantographs", "2", "--separation-m", "25", "--json", "--out", str(tmp_path / "o"))
    d = json.loads(out)
    ref = cm.steady_contact_forces(prof, 250 / 3.6, cm.SEED_ASM2, LumpedPantograph(), separation=25.0)
    assert [s["std"] for s in d["statistics"]] == pytest.approx(list(ref.sigma), rel=1e-12)
    for f in ("contact_force.csv", "contact_force.png", "steady.json"):
        assert (tmp_path / "o" / f).stat().st_size > 0


def test_steady_with_harmonics_and_text_output(capsys):
    code, out, _ = run(capsys, "analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3",
                       "--harmonic", "8:2.5:90")
    assert code == 0 and "sigma =" in out


def test_analytic_demo_writes_figures_and_summary(tmp_path, capsys):
    code, out, _ = run(capsys, "analytic", "demo", "--out", str(tmp_path))
    assert code == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    for f in s["figures"]:
        assert (tmp_path / f).stat().st_size > 10_000
    assert s["support_stiffness_from_kz_2538.7"] == pytest.approx(51.15, abs=0.005)
    assert s["fig17"]["max_gap_m"] < 0.5


BAD = [
    (["analytic", "receptance", "--speed-kmh", "300", "--freq-hz", "10", "--tension", "-5"],
     "--tension (T) must be > 0 (got -5)"),
    (["analytic", "receptance", "--speed-kmh", "300", "--freq-hz", "10", "--density", "0"],
     "--density (mu) must be > 0 (got 0)"),
    (["analytic", "receptance", "--speed-kmh", "300", "--freq-hz", "10", "--support-stiffness", "-1"],
     "--support-stiffness (k) must be > 0 (got -1)"),
    (["analytic", "receptance", "--speed-kmh", "-10", "--freq-hz", "10"], "--speed-kmh must be in [0, 2000] km/h (got -10)"),
    (["analytic", "steady", "--speed-kmh", "300", "--profile", "/no/such/file.txt"], "does not exist"),
    (["analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3", "--pantographs", "2",
      "--separation-m", "0"], "--separation-m must be > 0 m for 2 pantographs (got 0)"),
    (["analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3", "--pantographs", "2"],
     "--separation-m or --offsets is required with --pantographs 2"),
    (["analytic", "steady", "--speed-kmh", "300"], "give the initial height"),
    (["analytic", "receptance", "--speed-kmh", "1e300", "--freq-hz", "10"], "--speed-kmh must be in"),
    (["analytic", "receptance", "--speed-kmh", "300", "--freq-hz", "1e300"], "--freq-hz must be in"),
    (["analytic", "receptance", "--speed-kmh", "300", "--freq-hz", "1", "--tension", "1e308"],
     "--tension must be at most"),
    (["analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3", "--mean-force", "nan"],
     "--mean-force must be in [0, 10000] N (got nan)"),
    (["analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3", "--fmax-hz", "0"],
     "--fmax-hz must be in"),
]


@pytest.mark.parametrize("argv,message", BAD)
def test_bad_input_one_line_exit_2(argv, message, capsys):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("text,message", [
    ('[pantograph]\nm = "abc"\nc = [1.0]\nk = [1.0]\n', "'m' must be a list of numbers"),
    ("pantograph = 3\n", "must be a table"),
    ("", "lacks ['m', 'c', 'k']"),
    ('[pantograph]\nm = [1.0]\nc = [1.0]\nk = [1.0]\nk_h = "x"\n', "'k_h' must be a number"),
    ("[pantograph\n", "not valid TOML"),
])
def test_bad_pantograph_file(tmp_path, capsys, text, message):
    f = tmp_path / "p.toml"
    f.write_text(text)
    code, _, err = run(capsys, "analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3",
                       "--pantograph", str(f))
    assert code == 2 and message in err and err.count("\n") == 1


def test_out_is_an_existing_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    code, _, err = run(capsys, "analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3",
                       "--out", str(f))
    assert code == 2 and "not a folder" in err


def test_harmonic_mode_at_low_speed(capsys):
    code, out, _ = run(capsys, "analytic", "steady", "--speed-kmh", "10", "--harmonic", "7:3", "--json")
    assert code == 0 and json.loads(out)["statistics"][0]["std"] > 0


def test_malformed_profile_file(tmp_path, capsys):
    p = tmp_path / "z.txt"
    p.write_text("0 5.3\n1 5.3\nhello world\n")
    code, _, err = run(capsys, "analytic", "steady", "--speed-kmh", "300", "--profile", str(p))
    assert code == 2 and "line 3" in err and err.count("\n") == 1


def test_console_script_exit_status(tmp_path):
    """The installed entry point (as a user runs it) exits 2 on bad input, 0 otherwise."""
    cmd = [sys.executable, "-m", "orchestrator.apps.cli", "analytic", "receptance", "--speed-kmh", "300",
           "--freq-hz", "10"]
    ok = subprocess.run(cmd + ["--json"], capture_output=True, text=True)
    assert ok.returncode == 0 and json.loads(ok.stdout)["H11"]
    bad = subprocess.run(cmd + ["--tension", "-5"], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.strip().endswith("(got -5)")
    usage = subprocess.run(cmd[:4], capture_output=True, text=True)
    assert usage.returncode == 2


@pytest.mark.parametrize("argv", [
    ["analytic", "steady", "--speed-kmh", "300", "--harmonic", "7x3"],
    ["analytic", "receptance", "--speed-kmh", "abc", "--freq-hz", "1"],
    [],
])
def test_usage_errors_one_line_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and "--help" in err


def test_fe_static_writes_the_configuration_and_kz(tmp_path, capsys):
    """pcosim fe static: the seed line's k_z mean within 2 % of the paper's 2538.7 N/m, the
    z0 profile readable by the closed form, droppers in tension; the uniform string's k
    comes back as the design's 51.15 N/m^2 (Eq. 32 inverted)."""
    assert main(["fe", "static", "--out", str(tmp_path / "seed")]) == 0
    s = json.loads((tmp_path / "seed" / "fe_static.json").read_text())
    assert s["kz"]["mean_N_per_m"] == pytest.approx(2538.7, rel=0.02)
    assert s["dropper_tension_min_N"] > 0 and s["z0"]["largest_harmonics"] == [8, 7]
    prof = cm.read_profile(tmp_path / "seed" / "z0_profile.txt")
    assert prof.span_length == pytest.approx(65.0) and 5.29 < prof.z.min() < prof.z.max() <= 5.3 + 1e-5
    for f in ("kz.csv", "wires.csv", "stitch_wires.csv", "droppers.csv", "fe_static.png"):
        assert (tmp_path / "seed" / f).is_file()
    assert main(["fe", "static", "--design", "uniform_string", "--out", str(tmp_path / "us")]) == 0
    s = json.loads((tmp_path / "us" / "fe_static.json").read_text())
    assert s["kz"]["asm2_k_N_per_m2"] == pytest.approx(51.15, rel=1e-9)


@pytest.mark.parametrize("args, msg", [
    (["--mesh-size", "0"], "--mesh-size must be in [0.01, 5] m (got 0)"),
    (["--design", "nope"], "unknown design preset 'nope'"),
])
def test_fe_static_bad_input(tmp_path, capsys, args, msg):
    assert main(["fe", "static", "--out", str(tmp_path)] + args) == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and err.count("\n") == 0


def test_input_errors_exit_2_and_bugs_exit_1_with_a_traceback(monkeypatch, capsys):
    """Exactly the errors of the input (InputError) are one line and exit 2; anything else is
    a bug: its traceback and exit 1."""
    from orchestrator.apps import analytic

    def bad_input(a):
        raise cm.InputError("parameter 'x' must be > 0 (got -1)")

    def bug(a):
        raise TypeError("unsupported operand type(s) for +: 'int' and 'str'")

    argv = ["analytic", "receptance", "--speed-kmh", "300", "--freq-hz", "10"]
    monkeypatch.setattr(analytic, "cmd_receptance", bad_input)
    code, _, err = run(capsys, *argv)
    assert code == 2 and err == "pcosim: error: parameter 'x' must be > 0 (got -1)\n"
    monkeypatch.setattr(analytic, "cmd_receptance", bug)
    code, _, err = run(capsys, *argv)
    assert code == 1 and "Traceback (most recent call last)" in err and "TypeError: unsupported operand" in err
    assert "internal error" in err.splitlines()[-1]


def test_every_user_error_type_derives_from_input_error():
    from catenary_model.fe import DesignError
    from orchestrator.fmi import FmuRefusedError
    from orchestrator.scenario import ScenarioError
    import pcosim_base as pm

    for err in (cm.ParameterError, cm.ProfileError, DesignError, ScenarioError, FmuRefusedError, pm.ParameterError):
        assert issubclass(err, cm.InputError), err
    assert cm.ParameterError is pm.ParameterError  # one class, one home
