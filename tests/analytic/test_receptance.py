"""Receptances (Eqs. 12, 15-17) against direct quadrature of the Fourier integral (Eq. 8)."""
import numpy as np
import pytest
from tests.helpers.quadrature import quad_displacement

import catenary_model as cm

SEED = cm.SEED_ASM2
TWO_PI = 2 * np.pi

POINTS = [  # (f [Hz], v [km/h], xi [m])
    (10.0, 300.0, 0.0), (10.0, 300.0, 25.0), (10.0, 300.0, -25.0), (2.0, 200.0, -60.0),
    (0.77, 300.0, 0.0), (0.87, 200.0, -12.0), (15.0, 250.0, 5.0), (-10.0, 300.0, -13.0),
    (-3.0, 350.0, 30.0), (10.0, 0.0, 3.0), (10.0, 0.0, -7.0), (0.0, 0.0, 0.0), (0.0, 300.0, 20.0),
    (19.0, 350.0, -200.0),
]


@pytest.mark.parametrize("f_hz,v_kmh,xi", POINTS)
def test_residues_match_quadrature_asm2(f_hz, v_kmh, xi):
    """Relative agreement 1e-8 (the issue asks 1e-4; both are accurate to ~1e-13 here)."""
    w_res = complex(cm.displacement(xi, TWO_PI * f_hz, v_kmh / 3.6, SEED))
    w_quad = quad_displacement(xi, TWO_PI * f_hz, v_kmh / 3.6, SEED)
    assert abs(w_res - w_quad) <= 1e-8 * abs(w_quad)


@pytest.mark.parametrize("f_hz,v_kmh,xi", [(10.0, 300.0, 0.0), (2.0, 200.0, -15.0), (5.0, 250.0, 9.0)])
def test_residues_match_quadrature_asm1(f_hz, v_kmh, xi):
    p = cm.ASM1Parameters(c=0.3)
    w_res = complex(cm.displacement(xi, TWO_PI * f_hz, v_kmh / 3.6, p))
    w_quad = quad_displacement(xi, TWO_PI * f_hz, v_kmh / 3.6, p)
    assert abs(w_res - w_quad) <= 1e-8 * abs(w_quad)


def test_receptances_are_the_displacement_field():
    om, v, L = TWO_PI * 7.0, 250 / 3.6, 37.0
    h11, h12, h21 = cm.receptances(om, v, L, SEED)
    assert h11 == pytest.approx(complex(cm.displacement(0.0, om, v, SEED)), rel=1e-14)
    assert h12 == pytest.approx(complex(cm.displacement(L, om, v, SEED)), rel=1e-14)
    assert h21 == pytest.approx(complex(cm.displacement(-L, om, v, SEED)), rel=1e-14)
    assert h12 == pytest.approx(complex(cm.H12(om, v, L, SEED)), rel=1e-14)
    assert h21 == pytest.approx(complex(cm.H21(om, v, L, SEED)), rel=1e-14)


def test_paper_formulas_15_to_17():
    """The generic residue sums equal the paper's labelled-pole formulas."""
    om = TWO_PI * np.linspace(0.5, 20, 30)
    v, L = 300 / 3.6, 25.0
    lam = cm.dispersion_coefficients(om, v, SEED)[0]
    k1, k2, k3 = cm.labelled_poles(om, v, SEED)
    h11 = -1j / (lam * (k1 - k2) * (k1 - k3))
    h12 = -1j * np.exp(-1j * k1 * L) / (lam * (k1 - k2) * (k1 - k3))
    h21 = (1j * np.exp(1j * k2 * L) / (lam * (k2 - k1) * (k2 - k3))
           + 1j * np.exp(1j * k3 * L) / (lam * (k3 - k1) * (k3 - k2)))
    a, b, c = cm.receptances(om, v, L, SEED)
    assert np.allclose(a, h11, rtol=1e-12)
    assert np.allclose(b, h12, rtol=1e-12)
    assert np.allclose(c, h21, rtol=1e-12, atol=1e-18)


def test_conjugate_symmetry():
    """A real system: H(-Omega) = conj H(Omega) for H11, H12, H21."""
    om = TWO_PI * np.linspace(0.1, 25, 60)
    for v in (0.0, 200 / 3.6, 350 / 3.6):
        for L in (0.0, 13.0, 200.0):
            plus = cm.receptances(om, v, L, SEED)
            minus = cm.receptances(-om, v, L, SEED)
            for a, b in zip(plus, minus):
                assert np.allclose(b, np.conj(a), rtol=1e-12, atol=1e-20)


def test_static_stiffness_and_k_from_kz():
    """Eqs. 31-32: 1/H11(0, 0) = 2 sqrt(k T); k = 51.15 N/m^2 from k_z = 2538.7 N/m."""
    assert 1 / cm.H11(0.0, 0.0, SEED).real == pytest.approx(2 * np.sqrt(SEED.k * SEED.T), rel=1e-13)
    assert cm.support_stiffness_from_vertical_stiffness(2538.7, 31_500) == pytest.approx(51.15, abs=0.005)
    assert cm.vertical_stiffness(SEED) == pytest.approx(2538.7, abs=0.05)


def test_limit_v_and_omega_to_zero():
    """H11 -> 1/k_z continuously as v -> 0 and Omega -> 0 (through the cubic, lambda -> 0)."""
    kz = cm.vertical_stiffness(SEED)
    for v, om in [(1e-3, 1e-4), (1e-6, 1e-7), (1e-9, 0.0)]:
        assert complex(cm.H11(om, v, SEED)) == pytest.approx(1 / kz, rel=1e-4)
    assert complex(cm.H11(TWO_PI * 3, 1e-9, SEED)) == pytest.approx(complex(cm.H11(TWO_PI * 3, 0.0, SEED)),
                                                                     rel=1e-8)


def test_far_field_decays():
    om, v = TWO_PI * 10.0, 300 / 3.6
    assert abs(cm.H21(om, v, 1e5, SEED)) < 1e-20
    assert abs(cm.H12(om, v, 1e4, SEED)) < 1e-20


def test_bad_separation_is_refused():
    with pytest.raises(cm.ParameterError, match="separation"):
        cm.H12(1.0, 10.0, -1.0, SEED)


def _eq7_residual(xi, omega, v, p, h=1e-3):
    """Eq. 7 applied to W(xi) exp(i Omega t) in the moving frame, by finite differences in xi
    (written from the PDE, not from the dispersion coefficients)."""
    d = [complex(cm.displacement(xi + j * h, omega, v, p)) for j in (-2, -1, 0, 1, 2)]
    W = d[2]
    W1 = (d[3] - d[1]) / (2 * h)
    W2 = (d[3] - 2 * d[2] + d[1]) / h**2
    W3 = (d[4] - 2 * d[3] + 2 * d[1] - d[0]) / (2 * h**3)
    c = p.alpha * p.mu + p.beta * p.k
    # time derivatives at fixed x: d/dt -> i Omega - v d/dxi
    w_t = 1j * omega * W - v * W1
    w_tt = -omega**2 * W - 2j * omega * v * W1 + v**2 * W2
    w_xxt = 1j * omega * W2 - v * W3
    res = p.mu * w_tt - p.T * W2 + c * w_t - p.beta * p.T * w_xxt + p.k * W
    scale = abs(p.T * W2) + abs(p.k * W) + abs(p.mu * w_tt)
    return abs(res) / scale


@pytest.mark.parametrize("f_hz,v_kmh,xi", [(10.0, 300.0, 3.0), (10.0, 300.0, -4.0), (2.0, 200.0, 7.0),
                                           (15.0, 350.0, -2.5), (0.8, 250.0, 11.0)])
def test_displacement_satisfies_eq7_away_from_the_load(f_hz, v_kmh, xi):
    """Independent of the coefficient code: the PDE holds to finite-difference accuracy."""
    assert _eq7_residual(xi, TWO_PI * f_hz, v_kmh / 3.6, SEED) < 1e-5


@pytest.mark.parametrize("f_hz,v_kmh", [(10.0, 300.0), (0.5, 200.0), (10.0, 0.0)])
def test_force_balance(f_hz, v_kmh):
    """Integrating Eq. 7 over xi: (k + i c Omega - mu Omega^2) * integral W dxi = F.

    Gauss-Legendre (8 points per metre) over +-80 km, where W has decayed below 1e-9 of W(0),
    so the truncated tails are below 1e-6 of the integral.
    """
    om, v, p = TWO_PI * f_hz, v_kmh / 3.6, SEED
    c = p.alpha * p.mu + p.beta * p.k
    g, wg = np.polynomial.legendre.leggauss(8)
    # 1 m panels, and 1 mm panels within 1 m of the load for the k3 wave (decay length ~1 cm)
    fine = np.arange(-1.0, 1.0, 1e-3)
    edges = np.concatenate([np.arange(-80_000.0, -1.0, 1.0), fine, np.arange(1.0, 80_000.0, 1.0)])
    width = np.diff(np.append(edges, 80_000.0))
    x = (edges[:, None] + 0.5 * width[:, None] * (g + 1.0)).ravel()
    total = np.sum(cm.displacement(x, om, v, p) * (0.5 * width[:, None] * wg).ravel())
    for end in (-80_000.0, 80_000.0):
        assert abs(complex(cm.displacement(end, om, v, p))) < 1e-9 * abs(complex(cm.H11(om, v, p)))
    assert total * (p.k + 1j * c * om - p.mu * om**2) == pytest.approx(1.0, rel=1e-6)
