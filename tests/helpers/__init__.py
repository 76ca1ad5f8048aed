"""Test helpers: harmonic analysis of records (:mod:`.harmonic`), quadrature of Eq. 8
(:mod:`.quadrature`) and test-only
FMU scripts (``fmus/``, built by the tests that use them)."""
import subprocess
import sys
from pathlib import Path

import numpy as np

#: The checkout the tests run from (its tests, benchmarks and examples; pcosim itself is
#: imported as installed)
REPO_ROOT = Path(__file__).resolve().parents[2]
TEST_FMUS = Path(__file__).resolve().parent / "fmus"
#: The foreign pantograph FMUs' scripts (pythonfmu only, no pcosim code)
FOREIGN = Path(__file__).resolve().parents[1] / "fmus" / "foreign"


def build_foreign_fmus(out: Path) -> Path:
    """Both foreign pantograph FMUs into ``out``, built exactly as their author would:
    ``pythonfmu build -f SCRIPT``."""
    for script, extra in (("foreign_pantograph.py", []), ("foreign_pantograph_mm.py", ["foreign_pantograph.py"])):
        cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(FOREIGN / script), "-d", str(out)]
        done = subprocess.run(cmd + [str(FOREIGN / e) for e in extra], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    return out


def ecos_run(ssp, scenario, refs, h: float, n: int) -> dict:
    """Run an SSP archive in Ecos (ecospy) for ``n`` steps of ``h``: {ref: samples 0..n} of
    the variables ``refs`` ("instance.variable"). Ecos applies none of an archive's parameter
    sets: the scenario's Real and Integer parameters are set through its API first (Strings
    are left at the FMUs' start values)."""
    from ecospy import EcosSimulation
    sim = EcosSimulation(ssp_path=str(ssp), step_size=h)
    for inst in scenario.instances:
        for key, value in inst.parameters.items():
            if isinstance(value, int) and not isinstance(value, bool):
                sim.set_integer(f"{inst.name}::{key}", value)
            elif isinstance(value, float):
                sim.set_real(f"{inst.name}::{key}", value)
    sim.init()
    names = [x.replace(".", "::", 1) for x in refs]
    data = np.empty((n + 1, len(refs)))
    data[0] = [sim.get_real(x) for x in names]
    for k in range(1, n + 1):
        sim.step()
        data[k] = [sim.get_real(x) for x in names]
    sim.terminate()
    sim.free()
    return dict(zip(refs, data.T))
