"""The scripts in examples/ run as a user runs them (each in a process of its own, short),
and make no noise: no warning for pantograph slots a system does not use."""
import re
import subprocess
import sys

import pytest
from tests.helpers import REPO_ROOT



EXAMPLES = REPO_ROOT / "examples"


def _run(script: str, *args):
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True,
                          timeout=600, cwd=str(REPO_ROOT))
    assert "warning" not in (done.stdout + done.stderr).lower(), done.stdout + done.stderr
    return done


def test_fmpy_drives_the_catenary_fmu_alone(fmu_dir):
    done = _run("fmpy_catenary.py", "--stop-time", "1", "--fmu", str(fmu_dir / "CatenaryASM2.fmu"))
    assert done.returncode == 0, done.stderr
    m = re.search(r"(\d+) samples to x = ([\d.]+) m: wire displacement under the force ([\d.]+) mm", done.stdout)
    assert m and int(m.group(1)) == 1001 and float(m.group(2)) == pytest.approx(300 / 3.6, abs=0.1)
    assert 50 < float(m.group(3)) < 100  # about F / k_z, a little more when moving


def test_libcosim_example_runs():
    pytest.importorskip("libcosimpy", reason="libcosimpy is not installed")
    done = _run("libcosim_ssp.py", "--stop-time", "1")
    assert done.returncode == 0, done.stderr
    assert re.search(r"libcosim, 1000 steps of 0.001 s: contact force over the second half mean 1\d\d\.\d N", done.stdout)


def test_ecos_example_runs():
    try:
        import ecospy  # noqa: F401
    except (ImportError, OSError) as exc:
        pytest.skip(f"Ecos (ecospy) cannot be loaded here: {exc}")
    done = _run("ecos_ssp.py", "--stop-time", "1")
    assert done.returncode == 0, done.stderr
    assert re.search(r"Ecos, 2000 steps of 0.0005 s: contact force over the second half mean 1\d\d\.\d N", done.stdout)
