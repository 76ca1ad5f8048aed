"""The README's script and the public API it shows: the co-simulation block of "From Python"
runs as it is, and ``orchestrator`` names what a script needs and nothing else."""
import re
import subprocess
import sys

import orchestrator
from tests.helpers import REPO_ROOT

#: what a script needs: load a scenario, change it, run it, read its statistics and record,
#: run a study, export and load SSP archives, and the errors to catch
PUBLIC = {"InputError", "Scenario", "ScenarioError", "load_scenario", "RunResult", "run_scenario",
          "StudyResult", "load_study", "run_study", "export_ssp", "load_ssp"}


def test_the_public_api_names_what_a_script_needs_and_nothing_else():
    assert set(orchestrator.__all__) == PUBLIC
    for name in PUBLIC:
        assert getattr(orchestrator, name) is not None
    assert orchestrator.InputError is __import__("pcosim_base").InputError
    for internal in ("FmuInstance", "Execution", "Interrupts", "Jacobi", "build_fmus"):
        assert not hasattr(orchestrator, internal), internal


def _from_python_block() -> str:
    text = (REPO_ROOT / "README.md").read_text()
    section = text[text.index("## From Python\n"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_script_runs_a_cosimulation(tmp_path):
    """The block as a user would paste it, in an empty folder: it runs, prints the status,
    sigma and the closed-form check, and writes the run's folder and the SSP archive."""
    code = _from_python_block()
    assert "run_scenario" in code and "export_ssp" in code
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("completed ")
    sigma = float(re.match(r"sigma ([0-9.]+) N", lines[1]).group(1))
    assert 20 < sigma < 60  # the seed pantograph at 250 km/h on the shipped line
    assert eval(lines[2])["value"] < 0.01  # the closed form, 1 % on the largest harmonic
    assert (tmp_path / "results" / "script" / "summary.json").is_file()
    assert (tmp_path / "results" / "asm2_250.ssp").is_file()
