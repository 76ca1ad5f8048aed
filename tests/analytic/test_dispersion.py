"""Roots of the ASM2 dispersion polynomial (Eqs. 8-11, 34) against independent references."""
import mpmath
import numpy as np
import pytest

import catenary_model as cm

SEED = cm.SEED_ASM2
TWO_PI = 2 * np.pi


def _mp_roots(omega, v, params):
    lam, eta, tau, sig = (complex(c) for c in cm.dispersion_coefficients(omega, v, params))
    mpmath.mp.dps = 50
    coeffs = [mpmath.mpc(c) for c in (lam, eta, tau, sig)]
    if lam == 0:
        coeffs = coeffs[1:]
    try:  # mpmath >= 1.4 wants ascending powers
        roots = mpmath.polyroots(coeffs[::-1], maxsteps=400, extraprec=400, asc=True)
    except TypeError:
        roots = mpmath.polyroots(coeffs, maxsteps=400, extraprec=400)
    return sorted((complex(r) for r in roots), key=lambda z: (z.imag, z.real))


@pytest.mark.parametrize("v", [0.0, 1e-9, 1e-6, 1e-3, 0.5, 30.0, 83.3, 97.2, 146.0, 250.0])
@pytest.mark.parametrize("f_hz", [0.0, 0.3, 0.77, 10.0, -10.0, 40.0])
def test_roots_match_50_digit_reference(v, f_hz):
    """Every root to 1e-11 relative, including the huge one as lambda -> 0 (v -> 0)."""
    ours = cm.poles(TWO_PI * f_hz, v, SEED).kappa
    ours = sorted((complex(z) for z in ours if np.isfinite(z)), key=lambda z: (z.imag, z.real))
    ref = _mp_roots(TWO_PI * f_hz, v, SEED)
    assert len(ours) == len(ref)
    for a, b in zip(ours, ref):
        assert abs(a - b) <= 1e-11 * abs(b) + 1e-300


def test_no_loss_of_accuracy_down_to_underflow():
    """v from 1e-300 m/s up: the small roots and H11 stay exact (lambda ~ v underflows)."""
    mpmath.mp.dps = 60
    for v in np.logspace(-300, 2.3, 61):
        for f in (0.0, 0.77, 10.0):
            om = TWO_PI * f
            lam, eta, tau, sig = (complex(c) for c in cm.dispersion_coefficients(om, v, SEED))
            co = [mpmath.mpc(c) for c in ((lam, eta, tau, sig) if lam != 0 else (eta, tau, sig))]
            try:
                ref = mpmath.polyroots(co[::-1], maxsteps=500, extraprec=2000, asc=True)
            except TypeError:
                ref = mpmath.polyroots(co, maxsteps=500, extraprec=2000)
            ref = [complex(r) for r in ref]
            h_ref = sum(-1j / (3 * lam * r * r + 2 * eta * r + tau) for r in ref if r.imag < 0)
            ours = cm.poles(om, v, SEED).kappa
            for r in sorted(ref, key=abs)[:2]:
                assert np.min(np.abs(ours[np.isfinite(ours)] - r)) <= 1e-12 * abs(r)
            assert complex(cm.H11(om, v, SEED)) == pytest.approx(h_ref, rel=1e-12)


def test_small_lambda_by_tiny_beta():
    """A tiny Kelvin-Voigt coefficient gives a tiny lambda at full speed: still exact."""
    p = cm.ASM2Parameters(beta=1e-12)
    for f in (0.5, 10.0):
        ours = sorted((complex(z) for z in cm.poles(TWO_PI * f, 80.0, p).kappa),
                      key=lambda z: (z.imag, z.real))
        for a, b in zip(ours, _mp_roots(TWO_PI * f, 80.0, p)):
            assert abs(a - b) <= 1e-11 * abs(b)


def test_v0_is_quadratic_with_two_roots():
    """Eq. 34: at v = 0 the roots are +-sqrt(-sig/eta) and there is no third root."""
    p = cm.poles(TWO_PI * 10, 0.0, SEED)
    assert np.isnan(p.kappa[2])
    _, eta, _, sig = cm.dispersion_coefficients(TWO_PI * 10, 0.0, SEED)
    k = np.sqrt(-sig / eta)
    assert np.allclose(sorted(p.kappa[:2], key=lambda z: z.imag), sorted([k, -k], key=lambda z: z.imag),
                       rtol=1e-13)
    assert p.n_below == 1


def test_classification_by_sign_not_order():
    """At -Omega the roots are -conj of those at +Omega; the sign test follows them."""
    om = TWO_PI * np.linspace(0.2, 30, 40)
    pp, pm = cm.poles(om, 80.0, SEED), cm.poles(-om, 80.0, SEED)
    for i in range(om.size):
        a = sorted(pp.kappa[i], key=lambda z: (z.imag, z.real))
        b = sorted(-np.conj(pm.kappa[i]), key=lambda z: (z.imag, z.real))
        assert np.allclose(a, b, rtol=1e-12)
        assert pp.n_below[i] == pm.n_below[i] == 1
    assert np.array_equal(pp.below, pp.kappa.imag < 0)


def test_fig4_exactly_one_root_below_for_all_speeds():
    """Paper Fig. 4 / Sec. 3.3: at 10 Hz exactly one root has Im < 0 for v in (0, 350] km/h."""
    v = np.linspace(0.1, 350.0, 3500) / 3.6
    p = cm.poles(TWO_PI * 10.0, v, SEED)
    assert np.all(p.n_below == 1)
    assert np.all(p.above.sum(axis=-1) == 2)
    # and over the whole band used for sigma (0.5-20 Hz)
    f = np.linspace(0.5, 20.0, 40)[:, None]
    assert np.all(cm.poles(TWO_PI * f, v[None, ::50], SEED).n_below == 1)


def test_k3_strongly_damped_below_critical_speed():
    """k3 has a large imaginary part below v_c (~146 m/s), k2 a small one (Sec. 3.3)."""
    assert cm.critical_speed(SEED) == pytest.approx(146.2, abs=0.1)
    v = np.array([100, 200, 300, 350]) / 3.6
    k1, k2, k3 = cm.labelled_poles(TWO_PI * 10.0, v, SEED)
    assert np.all(k1.imag < 0) and np.all(k2.imag > 0)
    assert np.all(k3.imag > 50 * np.abs(k2.imag))
    assert np.all(np.abs(k2.imag) < 1e-2)


def test_asm1_closed_form_poles():
    """ASM1 (beta = 0) roots equal the paper's closed form, Eqs. 5-6."""
    p = cm.ASM1Parameters(c=0.5)
    om = TWO_PI * np.array([0.0, 0.4, 3.0, 10.0, 25.0])
    for v in (0.0, 20.0, 83.3, 140.0):
        k1, k2 = cm.asm1_poles(om, v, p)
        P = cm.poles(om, v, p)
        assert np.all(np.isnan(P.kappa[:, 2]))
        assert np.allclose(np.where(P.below, P.kappa, 0).sum(-1), k1, rtol=1e-12, atol=1e-15)
        assert np.allclose(np.where(P.above, P.kappa, 0).sum(-1), k2, rtol=1e-12, atol=1e-15)


def test_undamped_string_is_refused():
    with pytest.raises(cm.ParameterError, match="alpha"):
        cm.ASM2Parameters(alpha=0.0, beta=0.0)


def test_negative_speed_is_refused():
    with pytest.raises(cm.ParameterError, match="'v' must be >= 0"):
        cm.poles(1.0, -1.0, SEED)


def test_broadcast_shapes():
    om = TWO_PI * np.linspace(0.5, 20, 20)[None, :]
    v = np.linspace(1, 97, 50)[:, None]
    p = cm.poles(om, v, SEED)
    assert p.kappa.shape == (50, 20, 3)
    assert np.all(p.n_below == 1)
