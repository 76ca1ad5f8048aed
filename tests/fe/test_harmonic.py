"""FE wave analysis at v = 0 (Eqs. 37-40, Sec. 4.2) against the paper."""
from dataclasses import replace

import numpy as np
import pytest

import catenary_model as cm
from catenary_model.fe.design import load_design
from catenary_model.fe.harmonic import dominant_wavelength, windowed_dft
from catenary_model.fe.assembly import assemble, vertical_stiffness


def test_windowed_dft_finds_a_known_wavelength():
    """Independent of the FE: a decaying cosine of 13.7 m is found to the grid step."""
    dx = 0.05
    x = dx * np.arange(1, 4001)
    w = np.exp(-x / 150.0) * np.cos(2 * np.pi * x / 13.7 + 0.4)
    lam = np.linspace(5, 30, 2501)
    assert lam[np.nanargmax(windowed_dft(w, dx, lam))] == pytest.approx(13.7, abs=0.02)


def test_windowed_dft_is_the_direct_sum_of_eqs_38_40():
    """The blocked evaluation against the sum written out, wavelength by wavelength, for window
    lengths below, at and across block boundaries and beyond the record (nan): equal to a
    few units of rounding of the largest W."""
    rng = np.random.default_rng(3)
    dx, M = 0.05, 7
    w = rng.standard_normal(3000)
    lam = np.concatenate([np.linspace(0.005, 25.0, 997), [64 * dx / M, 128 * dx / M, 3000 * dx / M, 30.0]])
    direct = np.full(lam.size, np.nan)
    for j, L in enumerate(lam):
        N = int(round(M * L / dx))
        if 2 <= N <= w.size:
            n = np.arange(1, N + 1)
            direct[j] = 2.0 / N * abs(np.sum(w[:N] * np.exp(-2j * np.pi * n * M / N)))
    got = windowed_dft(w, dx, lam, M)
    assert np.array_equal(np.isnan(got), np.isnan(direct)) and np.isnan(got[-1]) and not np.isnan(got[-2])
    assert np.nanmax(np.abs(got - direct)) <= 1e-13 * np.nanmax(direct)


@pytest.fixture(scope="module")
def seed_model():
    return assemble(load_design("seed"))


def test_wavelength_at_10hz_of_the_seed_line(seed_model):
    """Paper, Fig. 10: 14.52 m from its FE model; target within 3 % (measured 14.475 m, -0.3 %)."""
    lam, _, _ = dominant_wavelength(seed_model, 2 * np.pi * 10.0)
    assert lam == pytest.approx(14.52, rel=0.03)


def test_fitted_density_10_to_40_hz(seed_model):
    """Paper, Table 1: mu = 1.4735 kg/m over 10-40 Hz; target within 3 % (measured 1.5024, +2.0 %),
    with k from our own mean k_z (Eq. 32)."""
    a = seed_model.config.support_x[seed_model.config.span_index]
    xs = seed_model.x_contact[(seed_model.x_contact >= a) & (seed_model.x_contact <= a + 65.0)]
    kz = np.trapezoid(vertical_stiffness(seed_model, xs), xs) / 65.0
    p = replace(cm.SEED_ASM2, k=cm.support_stiffness_from_vertical_stiffness(kz, 31_500.0))
    f = np.arange(10.0, 41.0, 2.0)
    lam = [dominant_wavelength(seed_model, 2 * np.pi * x)[0] for x in f]
    mu, rms = cm.fit_density(2 * np.pi * f, lam, p)
    assert mu == pytest.approx(1.4735, rel=0.03)
    assert rms < 0.5
