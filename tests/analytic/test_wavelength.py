"""Wavelength at v = 0 (Eqs. 33-36) and the least-squares fit of mu (Sec. 4.2)."""
from dataclasses import replace

import numpy as np
import pytest

import catenary_model as cm

SEED = cm.SEED_ASM2


def test_seed_wavelength_at_10hz():
    assert float(cm.wavelength_v0(2 * np.pi * 10, SEED)) == pytest.approx(14.69, abs=0.005)


def test_wavelength_is_the_period_of_the_standing_response():
    """Independent of Eq. 36: the spacing of the zero crossings of Re W(x) at v = 0."""
    for f in (10.0, 25.0):
        x = np.linspace(5.0, 80.0, 200_001)
        w = cm.displacement(x, 2 * np.pi * f, 0.0, SEED)
        # remove the slow decay: the phase of W advances by 2 pi per wavelength
        phase = np.unwrap(np.angle(w))
        slope = np.polyfit(x, phase, 1)[0]
        assert 2 * np.pi / abs(slope) == pytest.approx(float(cm.wavelength_v0(2 * np.pi * f, SEED)),
                                                      rel=1e-6)


def test_fit_recovers_density_from_exact_data():
    om = 2 * np.pi * np.linspace(10, 40, 31)
    data = cm.wavelength_v0(om, SEED)
    mu, rms = cm.fit_density(om, data, replace(SEED, mu=1.0))
    assert mu == pytest.approx(1.4735, rel=1e-9)
    assert rms < 1e-9


def test_fit_with_noisy_data():
    rng = np.random.default_rng(3)
    om = 2 * np.pi * np.linspace(10, 40, 61)
    data = cm.wavelength_v0(om, replace(SEED, mu=1.47)) * (1 + 0.01 * rng.standard_normal(om.size))
    mu, rms = cm.fit_density(om, data, SEED)
    assert mu == pytest.approx(1.47, rel=0.005)  # 1 % noise on 61 points: ~0.13 % in mu (1 sd)
    assert 0.0 < rms < 0.2


def test_fit_rejects_bad_data():
    with pytest.raises(cm.ParameterError, match="equal"):
        cm.fit_density([1.0, 2.0], [3.0], SEED)
    with pytest.raises(cm.ParameterError, match="> 0"):
        cm.fit_density([1.0, 2.0], [3.0, -1.0], SEED)


def test_mean_force_limit_eq41():
    assert float(cm.max_mean_contact_force(300)) == pytest.approx(157.3)
    assert float(cm.max_mean_contact_force(0)) == 70.0
