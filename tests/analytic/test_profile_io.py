"""Height-profile files: round trip and clear errors."""
import numpy as np
import pytest

import catenary_model as cm


def test_round_trip(tmp_path):
    prof = cm.harmonic_profile(65.0, {7: 3e-3, 8: 2e-3j}, mean=5.3, samples=130)
    path = cm.write_profile(tmp_path / "z0.txt", prof, comment="test")
    back = cm.read_profile(path)
    assert back.span_length == 65.0
    assert np.allclose(back.z, prof.z, rtol=0, atol=1e-11)
    assert np.allclose(back.harmonics()[2], prof.harmonics()[2], atol=1e-11)


def test_endpoint_included_with_header(tmp_path):
    x = np.linspace(0, 65, 131)
    z = 5.3 + 1e-3 * np.cos(2 * np.pi * 7 * x / 65)
    p = tmp_path / "z.csv"
    p.write_text("# span_length_m = 65\nx,z\n" + "\n".join(f"{a},{b}" for a, b in zip(x, z)))
    prof = cm.read_profile(p)
    assert prof.z.size == 130
    assert prof.harmonics()[2][6] == pytest.approx(1e-3, abs=1e-12)


def test_span_inferred_without_header(tmp_path):
    x = 65.0 * np.arange(100) / 100
    p = tmp_path / "z.txt"
    p.write_text("\n".join(f"{a} {5.3 + 1e-3 * np.cos(2 * np.pi * 7 * a / 65 + 0.2)}" for a in x))
    assert cm.read_profile(p).span_length == pytest.approx(65.0)


def test_repeated_endpoint_without_header(tmp_path):
    """Samples 0..65 m inclusive: the repeated endpoint is recognised, no leakage."""
    x = np.linspace(0, 65, 131)
    p = tmp_path / "z.txt"
    p.write_text("\n".join(f"{a} {5.3 + 1e-3 * np.cos(2 * np.pi * 7 * a / 65)}" for a in x))
    prof = cm.read_profile(p)
    assert prof.span_length == pytest.approx(65.0) and prof.z.size == 130
    Z = prof.harmonics()[2]
    assert abs(Z[6]) == pytest.approx(1e-3, abs=1e-12)
    assert np.max(np.abs(np.delete(Z, 6))) < 1e-12


def test_positions_rounded_to_a_millimetre(tmp_path):
    x = np.round(65.0 * np.arange(300) / 300, 3)
    p = tmp_path / "z.txt"
    p.write_text("# span_length_m = 65\n" + "\n".join(f"{a} {5.3 + 2e-3 * np.cos(2 * np.pi * 8 * a / 65)}"
                                                     for a in x))
    Z = cm.read_profile(p).harmonics()[2]
    assert abs(Z[7]) == pytest.approx(2e-3, rel=1e-3)


@pytest.mark.parametrize("text,match", [
    ("", "no samples"),
    ("0 1\n1 2\nfoo bar\n", "line 3"),
    ("0 1 2\n", "expected two numbers"),
    ("# span_length_m = 1e5e5\n0 1\n1 2\n2 3\n3 4\n", "must be a number"),
    ("0 5.3\n1 5.4\n2 5.3\n", "at least 4 samples"),
    ("0 5.3\n1 5.3\n3 5.3\n4 5.3\n5 5.3\n", "uniformly spaced"),
    ("0 5.3\n1 nan\n2 5.3\n3 5.3\n", "finite"),
])
def test_malformed_files(tmp_path, text, match):
    p = tmp_path / "bad.txt"
    p.write_text(text)
    with pytest.raises(cm.ProfileError, match=match):
        cm.read_profile(p)


def test_missing_file(tmp_path):
    with pytest.raises(cm.ProfileError, match="does not exist"):
        cm.read_profile(tmp_path / "nope.txt")


def _direct_harmonics(prof: cm.HeightProfile) -> np.ndarray:
    """Eq. 26 summed directly at the actual positions (O(N^2)): the reference."""
    N = prof.z.size
    kn = 2 * np.pi * np.arange(1, (N - 1) // 2 + 1) / prof.span_length
    return (2.0 / N) * np.exp(-1j * np.outer(kn, prof.x)) @ prof.z


@pytest.mark.parametrize("jitter", [0.0, 1e-4, 9e-3])
def test_harmonics_match_the_direct_sum(jitter):
    """Uniform positions and positions moved by up to 0.9 % of a step (random): the DFT-based
    series equals the direct sum to round-off, for every harmonic up to Nyquist."""
    rng = np.random.default_rng(7)
    N, span = 301, 65.0
    x = span * np.arange(N) / N + jitter * (span / N) * np.r_[0.0, rng.uniform(-1, 1, N - 1)]
    z = 1e-3 * rng.standard_normal(N)
    prof = cm.HeightProfile(x, z, span)
    Z = prof.harmonics()[2]
    ref = _direct_harmonics(prof)
    # the reference's own round-off: phases k x up to pi N are rounded to eps pi N (3e-13 here)
    assert np.max(np.abs(Z - ref)) <= 10 * np.finfo(float).eps * np.pi * N * np.max(np.abs(ref))


def test_largest_profile_is_fast_and_bounded():
    """MAX_PROFILE_SAMPLES samples: all harmonics in well under the memory of the direct sum
    (which would need N^2/2 complex numbers, 34 GB)."""
    N = cm.analytic.profile.MAX_PROFILE_SAMPLES
    prof = cm.harmonic_profile(65.0, {7: 3e-3}, mean=5.3, samples=N)
    Z = prof.harmonics()[2]
    assert Z.size == (N - 1) // 2 and abs(Z[6] - 3e-3) < 1e-15


@pytest.mark.parametrize("z,match", [
    (lambda n: np.full(n, 5.3) + np.r_[2.0, np.zeros(n - 1)], "within 1 m of the mean"),
    (lambda n: np.full(n, 5.3) + np.r_[1e300, np.zeros(n - 1)], "mean height must be within 100 m of 0"),
    (lambda n: np.full(n, 500.0), "mean height must be within 100 m of 0"),
])
def test_absurd_heights_are_refused(z, match):
    x = 65.0 * np.arange(8) / 8
    with pytest.raises(cm.ProfileError, match=match):
        cm.HeightProfile(x, z(8), 65.0)


def test_too_many_samples_are_refused(tmp_path):
    n = cm.analytic.profile.MAX_PROFILE_SAMPLES + 1
    with pytest.raises(cm.ProfileError, match=f"at most {n - 1} samples over the span"):
        cm.HeightProfile(65.0 * np.arange(n) / n, np.full(n, 5.3), 65.0)
    big = tmp_path / "big.txt"
    big.write_bytes(b"# padding\n" * (cm.analytic.profile.MAX_PROFILE_BYTES // 10 + 1))
    with pytest.raises(cm.ProfileError, match=r"is 16.0 MiB: at most 16 MiB \(65536 samples\) are read"):
        cm.read_profile(big)
