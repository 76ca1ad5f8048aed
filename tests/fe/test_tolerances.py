"""Installation tolerances: random dropper length errors in the design, and the static
configuration they give (checked against the wires' own equilibrium and a closed form)."""
from dataclasses import fields, replace

import numpy as np
import pytest

from catenary_model.fe import assemble
from catenary_model.fe.design import (G, MAX_DROPPER_LENGTH_SD, DesignError, Tolerances, design_from_dict,
                                      load_design, with_tolerances)
from catenary_model.fe.statics import TensionedBeam, dropper_length_errors, initial_configuration


@pytest.fixture(scope="module")
def seed():
    d = load_design("seed")
    return d, initial_configuration(d)


def _at_droppers(c):
    return np.searchsorted(c.x, c.dropper_x)


def _same(a, b) -> bool:
    """Every field of two configurations bitwise equal."""
    for f in fields(a):
        u, v = getattr(a, f.name), getattr(b, f.name)
        if f.name == "stitch_shapes":
            if len(u) != len(v) or not all(np.array_equal(p, q) for s, t in zip(u, v) for p, q in zip(s, t)):
                return False
        elif not np.array_equal(u, v):
            return False
    return True


def test_zero_sd_is_bitwise_the_design(seed):
    """sd = 0 (whatever the seed): the configuration and the assembled K and M as without tolerances."""
    d, c0 = seed
    d0 = with_tolerances(d, dropper_length_sd=0.0, dropper_seed=7)
    assert d0.tolerances == Tolerances(0.0, 7)
    c1 = initial_configuration(d0)
    assert _same(c0, c1) and np.array_equal(c1.dropper_length_error, np.zeros(c0.dropper_x.size))
    small = replace(d, spans=3)
    m0, m1 = assemble(small), assemble(with_tolerances(small, 0.0, 7))
    for A, B in ((m0.K, m1.K), (m0.M, m1.M)):
        assert np.array_equal(A.indptr, B.indptr) and np.array_equal(A.indices, B.indices)
        assert np.array_equal(A.data, B.data)


def test_the_seed_alone_fixes_the_configuration(seed):
    d, _ = seed
    a = initial_configuration(with_tolerances(d, 0.005, 3))
    b = initial_configuration(with_tolerances(d, 0.005, 3))
    other = initial_configuration(with_tolerances(d, 0.005, 4))
    assert _same(a, b)
    assert not np.array_equal(a.dropper_length_error, other.dropper_length_error)
    assert np.max(np.abs(a.z_contact - other.z_contact)) > 1e-4
    # at another sd the same seed gives the same errors, in proportion
    assert np.array_equal(dropper_length_errors(with_tolerances(d, 0.01, 3)), 2 * a.dropper_length_error)


def test_error_statistics_over_a_long_line():
    """1000 spans, N = 7000 droppers: the sample sd is within 4 standard errors of the sd
    (relative standard error 1/sqrt(2 (N - 1)), 3.4 % at 4 of them), the mean within
    4 sd/sqrt(N), the share within +-1 sd within 4 binomial standard errors of 68.27 %, and
    neighbouring droppers' errors uncorrelated (lag-1 correlation within 4/sqrt(N))."""
    sd = 0.005
    d = with_tolerances(replace(load_design("seed"), spans=1000), sd, 11)
    e = dropper_length_errors(d)
    n = e.size
    assert n == 7000
    assert abs(e.std(ddof=1) / sd - 1) < 4 / np.sqrt(2 * (n - 1))
    assert abs(e.mean()) < 4 * sd / np.sqrt(n)
    p = 0.682689
    assert abs(np.mean(np.abs(e) < sd) - p) < 4 * np.sqrt(p * (1 - p) / n)
    assert abs(np.corrcoef(e[:-1], e[1:])[0, 1]) < 4 / np.sqrt(n)


def test_droppers_are_cut_to_the_design_lengths_plus_the_errors(seed):
    """The lengths change by the error plus the bar's elastic stretch of the tension change
    (k = EA / its length); the contact wire moves at the droppers, not at the supports."""
    d, c0 = seed
    c = initial_configuration(with_tolerances(d, 0.005, 1))
    e = c.dropper_length_error
    k = d.droppers.EA / (c0.dropper_length + e)
    dT = c.dropper_tension - c0.dropper_tension
    assert np.allclose(c.dropper_length - c0.dropper_length, e + dT / k, rtol=0, atol=1e-12)
    assert np.array_equal(c.contact_height(c.support_x), c0.contact_height(c0.support_x))
    dz = (c.z_contact - c0.z_contact)[_at_droppers(c)]
    assert 2e-4 < dz.std() < 0.005 and np.all(np.abs(dz) < np.abs(e).max())
    assert np.corrcoef(e, dz)[0, 1] < -0.8  # a longer dropper, a lower contact wire


def test_the_configuration_is_an_equilibrium_of_the_wires():
    """With errors, the contact wire imposed at its new heights at the supports and droppers
    has the same shape and reactions equal to the new dropper tensions (less half a
    dropper's weight) and steady-arm forces; the messenger (en50318_2002: no stitch wires,
    a given dropper stiffness) under the new dropper tensions has its new shape."""
    d = with_tolerances(load_design("en50318_2002"), 0.005, 2)
    c = initial_configuration(d)
    i_sup, i_drop = np.searchsorted(c.x, c.support_x), _at_droppers(c)
    cw, mw, dr = d.contact_wire, d.messenger, d.droppers
    w_d = dr.mass_per_length * G * d.system_height
    beam = TensionedBeam(c.x, cw.EI, cw.T, -cw.mass_per_length * G)
    w, _, R = beam.solve(np.concatenate([i_sup, i_drop]), np.concatenate([c.z_contact[i_sup], c.z_contact[i_drop]]),
                         (i_drop, np.full(i_drop.size, -dr.clamp_mass_contact * G)))
    assert np.allclose(w, c.z_contact, rtol=0, atol=1e-9)
    assert np.allclose(R[i_sup.size:], c.dropper_tension - 0.5 * w_d, rtol=1e-8, atol=1e-6)
    assert np.allclose(R[:i_sup.size], c.support_force, rtol=1e-8, atol=1e-6)
    hang = c.dropper_tension + dr.clamp_mass_messenger * G
    top = d.contact_wire_height + d.system_height
    wm, _, _ = TensionedBeam(c.x, mw.EI, mw.T, -mw.mass_per_length * G).solve(
        i_sup, np.full(i_sup.size, top), (i_drop, -hang))
    assert np.allclose(wm, c.z_messenger, rtol=0, atol=1e-9)
    assert np.max(np.abs(c.dropper_tension - initial_configuration(load_design("en50318_2002")).dropper_tension)) > 1


def test_seed_line_with_errors_balances_and_keeps_the_stitch_wires_hung(seed):
    """The seed line (stitch wires) with errors: the droppers and steady arms still carry the
    contact wire's weight, and every stitch wire's end is where the messenger is."""
    d0, _ = seed
    d = with_tolerances(d0, 0.005, 5)
    c = initial_configuration(d)
    weight = d.contact_wire.mass_per_length * G * d.length + d.droppers.clamp_mass_contact * G * c.dropper_x.size
    w_d = d.droppers.mass_per_length * G * d.system_height
    assert np.sum(c.dropper_tension - 0.5 * w_d) + np.sum(c.support_force) == pytest.approx(weight, rel=1e-10)
    for xs, zs in c.stitch_shapes:
        for xe, ze in ((xs[0], zs[0]), (xs[-1], zs[-1])):
            assert ze == pytest.approx(c.z_messenger[int(np.argmin(np.abs(c.x - xe)))], abs=1e-9)


def test_one_dropper_longer_lowers_the_contact_wire_there(seed):
    """The mid-span dropper of the middle span (32.5 m, neighbours 8.32 m away) made longer by
    e = 10 mm, the others exact. Closed form for strings: the neighbouring droppers stay put
    (the contact wire pulls them down as hard as the messenger pulls them up,
    T_c dz_c = -T_m dz_m), so the dropper's two wires are springs in series of stiffness
    T (1/a + 1/b): the contact wire drops e T_m / (T_c + T_m) (a third of e), the messenger
    rises e T_c / (T_c + T_m), the tension falls by e (1/a + 1/b) T_c T_m / (T_c + T_m) and
    each neighbour carries half of it more. Bending and the dropper's stretch: within 3 %.
    A dropper shorter by e does the opposite (linear statics; its stiffness EA / (l + e) makes
    the two differ at second order in e / l)."""
    d, c0 = seed
    j = c0.span_index * d.dropper_count + 3
    e = np.zeros(c0.dropper_x.size)
    e[j] = 0.01
    c = initial_configuration(d, length_errors=e)
    i = _at_droppers(c)
    Tc, Tm = d.contact_wire.T, d.messenger.T
    a = b = 8.32
    dz_c = c.z_contact[i] - c0.z_contact[i]
    dz_m = c.z_messenger[i] - c0.z_messenger[i]
    dT = c.dropper_tension - c0.dropper_tension
    assert dz_c[j] == pytest.approx(-0.01 * Tm / (Tc + Tm), rel=0.03)
    assert dz_m[j] == pytest.approx(0.01 * Tc / (Tc + Tm), rel=0.03)
    assert dT[j] == pytest.approx(-0.01 * (1 / a + 1 / b) * Tc * Tm / (Tc + Tm), rel=0.03)
    assert dT[j - 1] == pytest.approx(-dT[j] / 2, rel=0.03) and dT[j + 1] == pytest.approx(-dT[j] / 2, rel=0.03)
    others = np.ones(e.size, dtype=bool)
    others[j - 1:j + 2] = False
    assert np.max(np.abs(dz_c[others])) < 1e-3 * 0.01 and np.max(np.abs(dz_c[[j - 1, j + 1]])) < 1e-3 * 0.01
    assert np.max(np.abs(dT[others])) < 0.01 * abs(dT[j])
    shorter = initial_configuration(d, length_errors=-e)
    assert np.allclose(shorter.z_contact - c0.z_contact, -(c.z_contact - c0.z_contact), rtol=0, atol=1e-6)


def _seed_dict():
    import tomllib
    from catenary_model.fe.design import DESIGN_DIR
    return tomllib.loads((DESIGN_DIR / "seed.toml").read_text())


def test_a_design_file_carries_tolerances():
    t = _seed_dict()
    t["tolerances"] = {"dropper_length_sd": 0.005, "dropper_seed": 1}
    d = design_from_dict(t, "seed.toml")
    assert d.tolerances == Tolerances(0.005, 1)
    assert with_tolerances(d, dropper_seed=2).tolerances == Tolerances(0.005, 2)  # None keeps the design's
    assert with_tolerances(d).tolerances == d.tolerances
    del t["tolerances"]
    assert design_from_dict(t, "seed.toml").tolerances == Tolerances(0.0, 0)


@pytest.mark.parametrize("table,message", [
    ({"dropper_length_sd": -0.001}, f"seed.toml [tolerances]: 'dropper_length_sd' must be in "
                                    f"[0, {MAX_DROPPER_LENGTH_SD:g}] m (got -0.001)"),
    ({"dropper_length_sd": 0.06}, "seed.toml [tolerances]: 'dropper_length_sd' must be in [0, 0.05] m (got 0.06)"),
    ({"dropper_length_sd": "5 mm"}, "seed.toml [tolerances]: 'dropper_length_sd' must be a number (got '5 mm')"),
    ({"dropper_length_sd": float("nan")}, "seed.toml [tolerances]: 'dropper_length_sd' must be finite (got nan)"),
    ({"dropper_seed": -1}, "seed.toml [tolerances]: 'dropper_seed' must be an integer >= 0 (got -1)"),
    ({"dropper_seed": 1.5}, "seed.toml [tolerances]: 'dropper_seed' must be an integer >= 0 (got 1.5)"),
    ({"dropper_seed": True}, "seed.toml [tolerances]: 'dropper_seed' must be an integer >= 0 (got True)"),
    ({"seed": 1}, "seed.toml [tolerances]: unknown key(s) ['seed']; valid keys are ['dropper_length_sd', "
                  "'dropper_seed']"),
])
def test_bad_tolerances_are_refused_in_one_line(table, message):
    t = _seed_dict()
    t["tolerances"] = table
    with pytest.raises(DesignError) as exc:
        design_from_dict(t, "seed.toml")
    assert str(exc.value) == message and "\n" not in message


def test_with_tolerances_checks_as_a_design_file():
    d = load_design("seed")
    with pytest.raises(DesignError, match=r"^design 'seed': 'dropper_length_sd' must be in \[0, 0.05\] m \(got 0.1\)$"):
        with_tolerances(d, dropper_length_sd=0.1)
    with pytest.raises(DesignError, match=r"^design 'seed': 'dropper_seed' must be an integer >= 0 \(got -3\)$"):
        with_tolerances(d, dropper_seed=-3)
    with pytest.raises(DesignError, match=r"^design 'uniform_string': 'dropper_length_sd' must be 0 for a line "
                                          r"without droppers \(got 0.005 m\)$"):
        with_tolerances(load_design("uniform_string"), dropper_length_sd=0.005)
    assert with_tolerances(d, dropper_seed=np.int64(4)).tolerances == Tolerances(0.0, 4)


def test_errors_that_slacken_a_dropper_are_refused(seed):
    d, c0 = seed
    with pytest.raises(DesignError) as exc:
        initial_configuration(with_tolerances(d, 0.05, 0))
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg.startswith("design 'seed': dropper at x = ") and "would go slack (tension -" in msg
    assert msg.endswith("is too large for this line ('dropper_length_sd' = 0.05 m, 'dropper_seed' = 0)")
    with pytest.raises(DesignError, match=r"'length_errors' must be 210 finite lengths \[m\], one per dropper "
                                          r"\(got shape \(3,\)\)$"):
        initial_configuration(d, length_errors=[0.0, 0.0, 0.0])
