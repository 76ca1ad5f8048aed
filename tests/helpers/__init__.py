"""Test helpers: harmonic analysis of records (:mod:`.harmonic`), quadrature of Eq. 8
(:mod:`.quadrature`), runs compared with the closed form (:mod:`.steady_check`), and test-only
FMU scripts (``fmus/``, built by the tests that use them)."""
from pathlib import Path

TEST_FMUS = Path(__file__).resolve().parent / "fmus"
