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
