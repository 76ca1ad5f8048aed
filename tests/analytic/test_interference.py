"""Optimal separations (Eqs. 46-49) and the phase budget of Table 2 (Eqs. 50-52)."""
import numpy as np
import pytest

import catenary_model as cm
from orchestrator.apps.analytic_demo import exact_trailing_minima
from pantograph_model import LumpedPantograph

SEED = cm.SEED_ASM2
HP = LumpedPantograph()
OM, V = 2 * np.pi * 10.0, 300 / 3.6


def test_lmin_values_of_the_seed_notes():
    """11.8, 24.8, 37.9, 50.9, 63.9 m ... at 10 Hz, 300 km/h."""
    L = cm.optimal_separations(OM, V, SEED, HP, L_max=70.0)
    assert np.allclose(L, [11.8, 24.8, 37.9, 50.9, 63.9], atol=0.06)
    assert np.allclose(np.diff(L), 2 * np.pi / (OM / V + cm.labelled_poles(OM, V, SEED)[1].real))


def test_lmin_near_minima_of_exact_solution():
    """Each L_min of Eq. 49 lies within 0.5 m of a local minimum of the exact |F2(L)| (Eq. 25)."""
    L_min = cm.optimal_separations(OM, V, SEED, HP, L_max=90.0)
    exact = exact_trailing_minima(OM, V, SEED, HP, L_max=92.0)
    gaps = [np.min(np.abs(exact - x)) for x in L_min]
    assert len(L_min) >= 6
    assert max(gaps) < 0.5
    # and at those minima the trailing force is well below the single-pantograph force
    F_single = abs(complex(cm.single_contact_force(1e-3, OM, V, SEED, HP)))
    F2 = np.abs(cm.double_contact_forces(1e-3, OM, V, L_min, SEED, HP)[1])
    assert np.all(F2 < 0.5 * F_single)


def test_approximation_is_exact_without_h12_and_k3():
    """Eq. 46 equals the 2x2 solution with H12 = 0 and the k3 wave dropped from H21."""
    L = np.linspace(1, 80, 50)
    lam = cm.dispersion_coefficients(OM, V, SEED)[0]
    k1, k2, k3 = cm.labelled_poles(OM, V, SEED)
    h21 = 1j * np.exp(1j * k2 * L) / (lam * (k2 - k1) * (k2 - k3))
    hs = HP(OM) + cm.H11(OM, V, SEED)
    F1 = -1e-3 * np.exp(1j * OM * L / V) / hs
    F2 = -(1e-3 + h21 * F1) / hs
    assert np.allclose(cm.approximate_trailing_force(1e-3, OM, V, L, SEED, HP), F2, rtol=1e-12)


def test_eq52_phase_budget_vanishes_at_lmin():
    """Table 2: at L_min the interference force opposes the trailing single force (Eq. 52 = Eq. 48)."""
    for f, vk in [(10.0, 300.0), (5.0, 200.0), (15.0, 350.0)]:
        om, v = 2 * np.pi * f, vk / 3.6
        L = cm.optimal_separations(om, v, SEED, HP, L_max=100.0)
        ph = cm.interference_phases(om, v, L, SEED, HP)
        assert np.allclose(ph["eq52_mismatch"], 0.0, atol=1e-9)
        off = cm.interference_phases(om, v, L + 3.0, SEED, HP)["eq52_mismatch"]
        assert np.all(np.abs(off) > 0.1)
        assert ph["cf_single_trailing"] == pytest.approx(-om * L / v)
