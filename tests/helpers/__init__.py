"""Test helpers: harmonic analysis of records (:mod:`.harmonic`), quadrature of Eq. 8
(:mod:`.quadrature`) and test-only
FMU scripts (``fmus/``, built by the tests that use them)."""
from pathlib import Path

TEST_FMUS = Path(__file__).resolve().parent / "fmus"
