"""The native FMUs in a host with no Python at all: ``benchmarks/native_loop.c``, a fixed-step
Jacobi master in C that loads the FMUs' binaries with dlopen, against our master's Jacobi on
the same native FMUs: the same scheme (values exchanged in initialisation, then outputs of
step k into step k + 1), so the last contact forces agree to round-off (asked 1e-9 of the
force)."""
import json
import shutil
import subprocess
import sys
import zipfile

import pytest
from fmpy import read_model_description


from orchestrator.native import fmi_headers, native_scenario
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario
from tests.helpers import REPO_ROOT
from orchestrator.shipped import SCENARIO_DIR

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux") or shutil.which("cc") is None,
                                reason="needs Linux (dlopen) and a C compiler")


def test_a_c_host_runs_the_native_fmus_as_our_master(tmp_path, native_dir):
    sc = load_scenario(SCENARIO_DIR / "asm2_single.toml").with_run(
        algorithm="jacobi", step=1e-3, stop_time=3.0, error_estimate=False)
    nat = native_scenario(sc, native_dir / "single")  # the FMUs of the session's asm2_single
    exe = tmp_path / "native_loop"
    subprocess.run(["cc", "-std=c99", "-O2", f"-I{fmi_headers()[0].parent}", "-o", str(exe),
                    str(REPO_ROOT / "benchmarks" / "native_loop.c"), "-ldl"], check=True)
    fmus = {}
    for inst in nat.instances:
        with zipfile.ZipFile(inst.fmu) as z:
            z.extractall(tmp_path / inst.name)
        md = read_model_description(str(tmp_path / inst.name))
        lib = tmp_path / inst.name / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
        fmus[inst.name] = (str(lib), md.guid, {v.name: v.valueReference for v in md.modelVariables})
    lib, guid, vr = fmus["catenary"]
    args = [str(exe), "0.001", "3.0", lib, guid]
    for i, _ in enumerate(nat.pantographs, start=1):
        args += [str(vr[f"F_contact_{i}"]), str(vr[f"z_wire_{i}"])]
    args.append("--")
    for role in nat.pantographs:
        lib, guid, vr = fmus[role.force.split(".")[0]]
        args += [lib, guid, str(vr["z_wire"]), str(vr["F_contact"])]
    theirs = json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)
    ours = run_scenario(nat, progress=False, write_plots=False)
    assert theirs["steps"] == 3000
    for role, F in zip(nat.pantographs, theirs["last_forces_N"]):
        assert F == pytest.approx(ours.data[role.force][-1], rel=1e-9), role.name
        assert abs(F - 157.3) > 1.0  # the force has moved off its static value
