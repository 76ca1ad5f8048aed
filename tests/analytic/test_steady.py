"""Steady coupled contact forces (Eqs. 24-30) and sigma (Eq. 45)."""
import numpy as np
import pytest

import catenary_model as cm
from pantograph_model import LumpedPantograph

SEED = cm.SEED_ASM2
HP = LumpedPantograph()
TWO_PI = 2 * np.pi


@pytest.fixture
def profile():
    """Several harmonics of a 65 m span, the 7th and 8th largest (a few mm), phases mixed."""
    amps = {1: 0.6e-3, 2: 0.4e-3 * np.exp(1j), 3: 0.3e-3j, 7: 3e-3 * np.exp(0.4j),
            8: 2.5e-3 * np.exp(-1.1j), 14: 0.5e-3, 15: 0.4e-3 * np.exp(2j)}
    return cm.harmonic_profile(65.0, amps, mean=5.3, samples=650)


def test_fourier_coefficients_recover_the_harmonics(profile):
    n, kn, Z = profile.harmonics()
    assert profile.mean == pytest.approx(5.3, abs=1e-13)
    assert Z[6] == pytest.approx(3e-3 * np.exp(0.4j), abs=1e-14)
    assert Z[13] == pytest.approx(0.5e-3, abs=1e-14)
    assert np.max(np.abs(Z[[3, 4, 5, 8, 20, 100]])) < 1e-13  # round-off of the 5.3 m mean
    assert np.allclose(kn, TWO_PI * n / 65.0)
    x = np.linspace(0, 130, 77)
    assert np.allclose(profile.evaluate(x), np.interp(x % 65.0, np.r_[profile.x, 65.0],
                                                       np.r_[profile.z, profile.z[0]]), atol=2e-5)


def test_phase_refers_to_x0_even_with_offset_samples():
    x = 1.5 + 65.0 * np.arange(400) / 400
    z = 1e-3 * np.cos(TWO_PI * 7 * x / 65.0 + 0.3)
    _, _, Z = cm.HeightProfile(x, z, 65.0).harmonics()
    assert Z[6] == pytest.approx(1e-3 * np.exp(0.3j), abs=1e-14)


def test_single_force_static_limit():
    """v -> 0, Omega -> 0: F -> -Z/(Hp(0) + 1/k_z) (spring in series with the static string)."""
    kz = cm.vertical_stiffness(SEED)
    F = complex(cm.single_contact_force(1e-3, 1e-6, 1e-5, SEED, HP))
    assert F == pytest.approx(-1e-3 / (HP.static_head_flexibility() + 1 / kz), rel=1e-5)


def test_static_limit_with_a_stiff_pantograph():
    """With Hp(0) << 1/k_z the limit F -> -Z k_z tests H11 itself, not the pantograph."""
    from pantograph_model import PantographParameters
    stiff = LumpedPantograph(PantographParameters(m=(1.0,), c=(10.0,), k=(1e7,), k_h=1e8))
    kz = cm.vertical_stiffness(SEED)
    assert stiff.static_head_flexibility() * kz < 1e-3
    F = complex(cm.single_contact_force(1e-3, 1e-6, 1e-5, SEED, stiff))
    assert F == pytest.approx(-1e-3 / (stiff.static_head_flexibility() + 1 / kz), rel=1e-5)
    assert F == pytest.approx(-1e-3 * kz, rel=2e-3)


def test_single_force_solves_interface_equation(profile):
    res = cm.steady_contact_forces(profile, 300 / 3.6, SEED, HP)
    wire = res.Z + cm.H11(res.omega, res.speed, SEED) * res.F[0]
    head = -HP(res.omega) * res.F[0]
    assert np.allclose(wire, head, rtol=1e-12, atol=1e-18)


def test_double_forces_solve_eq24(profile):
    v, L = 250 / 3.6, 25.0
    res = cm.steady_contact_forces(profile, v, SEED, HP, separation=L)
    h11, h12, h21 = cm.receptances(res.omega, v, L, SEED)
    hp = HP(res.omega)
    for j in range(res.n.size):
        A = np.array([[-hp[j] - h11[j], -h12[j]], [-h21[j], -hp[j] - h11[j]]])
        rhs = np.array([res.Z[j] * np.exp(1j * res.omega[j] * L / v), res.Z[j]])
        assert np.allclose(np.linalg.solve(A, rhs), res.F[:, j], rtol=1e-10)


def test_two_pantographs_far_apart_decouple(profile):
    """At very large L, H12, H21 -> 0: each pantograph is a single one (leading with its phase)."""
    v = 300 / 3.6
    n, kn, Z = profile.harmonics(20)
    om = kn * v
    L = 1e7  # the k2 wave near the 0.8 Hz moving-frame resonance decays over ~20 km
    assert np.max(np.abs(cm.H21(om, v, L, SEED) / cm.H11(om, v, SEED))) < 1e-12
    F1, F2 = cm.double_contact_forces(Z, om, v, L, SEED, HP)
    Fs = cm.single_contact_force(Z, om, v, SEED, HP)
    assert np.allclose(F2, Fs, rtol=1e-10)
    assert np.allclose(F1, Fs * np.exp(1j * om * L / v), rtol=1e-10)


def test_sigma_equals_time_domain_std(profile):
    """Parseval: Eq. 45 equals the standard deviation of the reconstructed history over a span."""
    for sep in (None, 25.0):
        res = cm.steady_contact_forces(profile, 200 / 3.6, SEED, HP, separation=sep, mean_force=120.0)
        T = 65.0 / res.speed
        t = np.arange(4096) * T / 4096
        F = res.time_history(t)
        assert np.allclose(F.mean(axis=1), 120.0, atol=1e-9)
        assert np.allclose(F.std(axis=1), res.sigma, rtol=1e-10)


def test_mean_force_changes_no_harmonic(profile):
    a = cm.steady_contact_forces(profile, 300 / 3.6, SEED, HP, mean_force=0.0)
    b = cm.steady_contact_forces(profile, 300 / 3.6, SEED, HP, mean_force=157.3)
    assert np.array_equal(a.F, b.F)
    assert b.statistics()[0]["stat_max"] == pytest.approx(157.3 + 3 * b.sigma[0])


def test_only_harmonics_below_fmax(profile):
    res = cm.steady_contact_forces(profile, 350 / 3.6, SEED, HP)
    assert np.all(res.omega < TWO_PI * 20)
    assert res.n.max() == int(np.ceil(20 * 65 / (350 / 3.6))) - 1


def test_sigma_vs_speed_matches_pointwise(profile):
    speeds = np.linspace(200, 350, 16) / 3.6
    for sep in (None, 37.0):
        curve = cm.sigma_vs_speed(profile, speeds, SEED, HP, separation=sep)
        for i, v in enumerate(speeds):
            ref = cm.steady_contact_forces(profile, v, SEED, HP, separation=sep).sigma
            assert np.allclose(curve[:, i], ref, rtol=1e-12)


def test_sigma_vs_speed_with_free_roof_spring(profile):
    """A chain with no roof spring is singular at Omega = 0; no harmonic is at 0."""
    from pantograph_model import PantographParameters
    free = LumpedPantograph(PantographParameters(k=(7000.0, 14100.0, 0.0)))
    speeds = np.array([200.0, 300.0]) / 3.6
    curve = cm.sigma_vs_speed(profile, speeds, SEED, free)
    ref = [cm.steady_contact_forces(profile, v, SEED, free).sigma[0] for v in speeds]
    assert np.allclose(curve[0], ref, rtol=1e-12)


def test_errors_name_the_parameter(profile):
    with pytest.raises(cm.ParameterError, match="'speed' must be > 0"):
        cm.steady_contact_forces(profile, 0.0, SEED, HP)
    with pytest.raises(cm.ParameterError, match="'separation' must be > 0"):
        cm.steady_contact_forces(profile, 50.0, SEED, HP, separation=-2.0)
    coarse = cm.harmonic_profile(65.0, {1: 1e-3}, samples=8)
    with pytest.raises(cm.ParameterError, match="too few"):
        cm.steady_contact_forces(coarse, 80.0, SEED, HP)
