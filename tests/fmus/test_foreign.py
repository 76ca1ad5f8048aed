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
from orchestrator.build import REPO_ROOT
from orchestrator.scenario import load_scenario
from pantograph_model import PantographParameters

FOREIGN = Path(__file__).resolve().parent / "foreign"
SINGLE = REPO_ROOT / "scenarios" / "asm2_single.toml"
#: the foreign pantographs' own values, as their author states them
THEIR_PANTOGRAPH = PantographParameters(m=(7.2, 15.0), c=(10.0, 90.0), k=(4200.0, 50.0), k_h=50_000.0)
TRANSFORMED = '''connections = [
  { source = "pantograph.F_contact", target = "catenary.F_contact_1", factor = -1.0 },
  { source = "catenary.z_wire_1", target = "pantograph.z_wire", factor = 1000.0 },
]'''


@pytest.fixture(scope="module")
def foreign_fmus(tmp_path_factory):
    """Both foreign FMUs, built exactly as their author would: `pythonfmu build -f SCRIPT`."""
    out = tmp_path_factory.mktemp("foreign")
    for script, extra in (("foreign_pantograph.py", []), ("foreign_pantograph_mm.py", ["foreign_pantograph.py"])):
        cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(FOREIGN / script), "-d", str(out)]
        done = subprocess.run(cmd + [str(FOREIGN / e) for e in extra], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    return out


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
    done = _run(scenario, tmp_path / "out", "--algorithm", "gauss-seidel", "--step", "0.0002")
    assert done.returncode == 0, done.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["transformations"]["catenary.F_contact_1"]["factor"] == -1.0
    assert s["transformations"]["pantograph.z_wire"]["factor"] == 1000.0
    assert s["pantographs"]["pantograph"]["mean"] > 0  # the catenary's input: the contact force
    amp, phase, sigma = _errors(scenario, tmp_path / "out")
    assert amp < 0.01 and phase < 0.02 and sigma < 0.01, (amp, phase, sigma)
