"""Test helpers: harmonic analysis of records (:mod:`.harmonic`), quadrature of Eq. 8
(:mod:`.quadrature`) and test-only
FMU scripts (``fmus/``, built by the tests that use them)."""
import subprocess
import sys
from pathlib import Path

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
