"""Assembled FE catenary: matrices and the static stiffness k_z."""
import numpy as np
import pytest

from catenary_model.fe.design import load_design
from catenary_model.fe.assembly import assemble, vertical_stiffness


@pytest.fixture(scope="module")
def seed_model():
    return assemble(load_design("seed"))


def test_matrices_symmetric_and_mass_positive(seed_model):
    K, M = seed_model.K, seed_model.M
    assert abs(K - K.T).max() < 1e-6 * abs(K).max()
    assert abs(M - M.T).max() < 1e-12 * abs(M).max()
    rng = np.random.default_rng(0)
    v = rng.standard_normal((K.shape[0], 4))
    assert np.all(np.einsum("ij,ij->j", v, M @ v) > 0)
    assert np.all(np.einsum("ij,ij->j", v, K @ v) > 0)


def _span_nodes(model, span):
    a = model.config.support_x[span]
    L = model.design.span_length
    return model.x_contact[(model.x_contact >= a) & (model.x_contact <= a + L + 1e-9)], a


def test_kz_symmetric_in_an_interior_span(seed_model):
    x, a = _span_nodes(seed_model, 15)
    kz = vertical_stiffness(seed_model, x)
    mirror = vertical_stiffness(seed_model, a + seed_model.design.span_length - (x - a))
    assert np.allclose(kz, mirror, rtol=1e-6)


def test_kz_converges_with_the_mesh():
    """k_z at a support, the first dropper and mid-span for elements of 1, 0.5, 0.25 m:
    successive differences shrink by ~3.5 (order ~1.8; the contact wire's bending length,
    sqrt(EI/T) = 0.09 m, is below the element size), 0.1 % or less at 0.25 m."""
    d = load_design("seed")
    a = 15 * d.span_length
    pts = a + np.array([0.0, 6.0, 32.5])
    k = [vertical_stiffness(assemble(d, mesh_size=h), pts) for h in (1.0, 0.5, 0.25)]
    d1, d2 = np.abs(k[1] - k[0]), np.abs(k[2] - k[1])
    assert np.all(d2 < d1 / 3) and np.all(d2 / k[2] < 1e-3)


def test_kz_of_the_seed_line_meets_the_papers_figures(seed_model):
    """Paper: mean 2538.7 N/m, about 2200-2800 N/m along a span (Fig. 7). Target:
    the mean within 2 %, the profile inside that band. Calibrated (seed.toml) to
    mean 2513 N/m (-1.0 %) and 2209-2791 N/m; uncalibrated it was 2787 N/m, 2347-3306 N/m."""
    x, _ = _span_nodes(seed_model, 15)
    kz = vertical_stiffness(seed_model, x)
    mean = np.trapezoid(kz, x) / seed_model.design.span_length
    assert mean == pytest.approx(2538.7, rel=0.02)
    assert kz.min() > 2200 and kz.max() < 2800


def test_uniform_string_against_the_closed_form():
    """The uniform_string preset is ASM2's Eq. 7 discretised: k_z = 2 sqrt(k T) (Eq. 31).

    A string's elements release their end slopes (its exact solution has a kink under a point
    load, which shared C1 slopes cannot follow: with them the error was first order, +3 N/m at
    0.25 m); with released slopes the point stiffness is exact at any element size."""
    import catenary_model as cm
    d = load_design("uniform_string")
    exact = 2 * np.sqrt(d.foundation.stiffness * d.contact_wire.T)
    for h in (1.0, 0.5, 0.25):
        assert vertical_stiffness(assemble(d, mesh_size=h), [975.0])[0] == pytest.approx(exact, rel=1e-9)
    from catenary_model.fe.harmonic import dominant_wavelength
    m = assemble(d)
    lam = dominant_wavelength(m, 2 * np.pi * 10.0)[0]
    assert lam == pytest.approx(float(cm.wavelength_v0(2 * np.pi * 10.0, cm.SEED_ASM2)), rel=5e-3)
