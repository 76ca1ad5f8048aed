"""Lumped pantograph: matrices and receptance Hp (Eq. 18)."""
import numpy as np
import pytest

from pantograph_model import LumpedPantograph, PantographParameters
from pcosim_base import ParameterError

SEED = LumpedPantograph()


def _ladder(p: PantographParameters, om):
    """Independent: the chain's head receptance by a continued fraction from the roof up."""
    Z = 0
    for i in reversed(range(p.n_masses)):
        s = p.k[i] + 1j * om * p.c[i]
        below = s if i == p.n_masses - 1 else s * Z / (s + Z)
        Z = -om**2 * p.m[i] + below
    return 1 / p.k_h + 1 / Z


def test_matrices_of_the_seed_chain():
    assert np.array_equal(SEED.M, np.diag([6.6, 5.8, 5.8]))
    assert np.array_equal(SEED.K, [[7000, -7000, 0], [-7000, 21100, -14100], [0, -14100, 14180]])
    assert np.array_equal(SEED.C, [[0, 0, 0], [0, 0, 0], [0, 0, 70]])


def test_static_receptance_is_springs_in_series():
    assert SEED.static_head_flexibility() == pytest.approx(1 / 5e4 + 1 / 7000 + 1 / 14100 + 1 / 80, rel=1e-14)


def test_receptance_matches_continued_fraction():
    om = 2 * np.pi * np.linspace(-25, 25, 101)
    for p in (SEED.params, PantographParameters(m=(7.2, 15.0), c=(10.0, 90.0), k=(4200.0, 50.0)),
              PantographParameters(m=(3.0,), c=(5.0,), k=(900.0,), k_h=1e5)):
        assert np.allclose(LumpedPantograph(p).receptance(om), _ladder(p, om), rtol=1e-12)


def test_one_mass_closed_form():
    p = PantographParameters(m=(2.0,), c=(3.0,), k=(500.0,), k_h=4e4)
    om = np.array([0.0, 5.0, 15.8, 40.0])
    assert np.allclose(LumpedPantograph(p)(om), 1 / 4e4 + 1 / (500 - 2 * om**2 + 3j * om), rtol=1e-14)


def test_conjugate_symmetry():
    om = np.linspace(0.1, 150, 50)
    assert np.allclose(SEED(-om), np.conj(SEED(om)), rtol=1e-14)


def test_state_space_eigenvalues_are_the_free_modes():
    A, _ = SEED.state_space()
    for s in np.linalg.eigvals(A):
        D = s**2 * SEED.M + s * SEED.C + SEED.K
        assert abs(np.linalg.det(D)) < 1e-6 * np.prod(np.diag(SEED.K))


def test_static_displacement_balances_forces():
    F = 150.0
    q = SEED.static_displacement(contact_force=F, uplift_force=F)
    # with equal uplift and contact force, only internal springs carry F; the roof spring none
    assert q[-1] == pytest.approx(0.0, abs=1e-12)
    assert q[0] - q[1] == pytest.approx(-F / 7000)


@pytest.mark.parametrize("kwargs,match", [
    (dict(m=(6.6, -1.0, 5.8)), r"'m\[2\]' must be > 0 \(got -1\)"),
    (dict(k=(7000.0, 14100.0)), "'k' must have one value per mass"),
    (dict(c=(0.0, -2.0, 70.0)), r"'c\[2\]' must be >= 0"),
    (dict(k_h=0.0), "'k_h' must be > 0"),
    (dict(m=()), "at least one mass"),
])
def test_bad_parameters(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        PantographParameters(**kwargs)


def test_toml(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('[pantograph]\nm = [7.2, 15.0]\nc = [10.0, 90.0]\nk = [4200.0, 50.0]\nname = "EN 50318"\n')
    p = PantographParameters.from_toml(f)
    assert p.n_masses == 2 and p.k_h == 5e4
    f.write_text('[pantograph]\nmass = [1.0]\n')
    with pytest.raises(ParameterError, match="unknown pantograph key"):
        PantographParameters.from_toml(f)
