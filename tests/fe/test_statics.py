"""Static initial configuration: tensioned-beam elements
against closed forms, and the seed line's equilibrium."""
from dataclasses import replace

import numpy as np
import pytest

from catenary_model.fe.design import G, DesignError, load_design
from catenary_model.fe.statics import TensionedBeam, initial_configuration


def test_string_sag_is_the_parabola():
    """EI = 0: w = -q x (L - x) / (2 T), reproduced exactly by the cubic elements."""
    L, T, q = 65.0, 31_500.0, -1.374 * G
    x = np.linspace(0, L, 261)
    w, _, R = TensionedBeam(x, 0.0, T, q).solve([0, x.size - 1], [0.0, 0.0])
    assert np.allclose(w, q * x * (L - x) / (2 * T), rtol=0, atol=1e-12)
    assert R == pytest.approx([-q * L / 2, -q * L / 2])  # each end carries half the weight


def test_tensioned_beam_against_its_closed_form():
    """Pinned ends, uniform load, EI > 0: w = (q/T)[x(L-x)/2 ... cosh terms] (kappa^2 = T/EI);
    rotations free at the ends (the Hermite slope dofs are left free)."""
    L, T, EI, q = 10.0, 2000.0, 800.0, -50.0
    x = np.linspace(0, L, 401)
    w, _, _ = TensionedBeam(x, EI, T, q).solve([0, x.size - 1], [0.0, 0.0])
    k = np.sqrt(T / EI)
    ref = (q / T) * (x * (L - x) / 2 + (np.cosh(k * (x - L / 2)) / np.cosh(k * L / 2) - 1) / k**2)
    assert np.max(np.abs(w - ref)) < 1e-7 * np.max(np.abs(ref))


@pytest.fixture(scope="module")
def seed():
    return load_design("seed"), initial_configuration(load_design("seed"))


def test_seed_contact_wire_height(seed):
    """z0 within the paper's 5.292-5.302 m (Fig. 12), 7th and 8th harmonics largest (Fig. 13)."""
    _, c = seed
    p = c.z0_profile()
    assert 5.292 <= p.z.min() < p.z.max() <= 5.302
    n, _, Z = p.harmonics(20)
    assert set(n[np.argsort(-np.abs(Z))[:2]]) == {7, 8}


def test_seed_droppers_all_in_tension_and_symmetric(seed):
    d, c = seed
    assert np.all(c.dropper_tension > 0) and np.all(c.dropper_length > 0)
    mid = c.span_index * d.dropper_count
    span = c.dropper_length[mid:mid + d.dropper_count]
    assert np.allclose(span, span[::-1], atol=1e-9)
    assert span[0] > span[len(span) // 2]  # longest at the supports, shortest at mid-span


def test_vertical_equilibrium_of_the_contact_wire(seed):
    """Droppers and steady arms carry the contact wire and the clamps on it."""
    d, c = seed
    weight = d.contact_wire.mass_per_length * G * d.length + d.droppers.clamp_mass_contact * G * c.dropper_x.size
    w_dropper = d.droppers.mass_per_length * G * d.system_height
    carried = np.sum(c.dropper_tension - 0.5 * w_dropper) + np.sum(c.support_force)
    assert carried == pytest.approx(weight, rel=1e-10)


def test_design_heights_hold_at_supports_and_droppers(seed):
    d, c = seed
    assert np.allclose(c.contact_height(c.support_x), d.contact_wire_height, atol=1e-12)
    assert np.allclose(c.contact_height(c.dropper_x), d.contact_wire_height, atol=1e-12)


def test_a_messenger_too_low_is_refused():
    d = load_design("seed")
    with pytest.raises(DesignError, match=r"the messenger \(tension 15750 N, system height 0\.05 m\) lies below the "
                                          "contact wire there"):
        initial_configuration(replace(d, system_height=0.05))


def test_stitch_wires_hang_from_the_sagging_messenger(tmp_path):
    """The stitch wires' ends are where the messenger is (iterated with its sag), also at the
    line's end supports; every dropper is in tension with a length between 0.3 and 1.4 m, the
    same in the first span as in the middle one (to 1 cm), and the configuration is written."""
    from catenary_model.fe.design import load_design
    from catenary_model.fe.statics import initial_configuration
    conf = initial_configuration(load_design("seed"), 0.5)
    n = len(load_design("seed").droppers.positions)
    mid = conf.span_index * n
    assert np.allclose(conf.dropper_length[:n], conf.dropper_length[mid:mid + n], atol=0.01)
    assert conf.dropper_length.min() > 0.3 and conf.dropper_length.max() < 1.4
    for xs, zs in conf.stitch_shapes:  # each end at the messenger's height there (or a support)
        for xe, ze in ((xs[0], zs[0]), (xs[-1], zs[-1])):
            i = int(np.argmin(np.abs(conf.x - xe)))
            assert ze == pytest.approx(conf.z_messenger[i], abs=1e-9)
    names = conf.write(tmp_path)
    assert names == ["wires.csv", "stitch_wires.csv", "droppers.csv"]
    d = np.loadtxt(tmp_path / "droppers.csv", delimiter=",", skiprows=1)
    assert d.shape == (conf.dropper_x.size, 3) and np.all(d[:, 2] > 0)


def _stitch_ends_on_the_messenger(conf):
    for xs, zs in conf.stitch_shapes:
        for xe, ze in ((xs[0], zs[0]), (xs[-1], zs[-1])):
            i = int(np.argmin(np.abs(conf.x - xe)))
            assert ze == pytest.approx(conf.z_messenger[i], abs=1e-9)


def test_the_stitch_wires_ends_are_solved_for_where_passes_would_not_settle(monkeypatch):
    """Passes of the stitch wires' and the messenger's heights settle only while the stitch
    wires pull less than the messenger holds; past that (a stitch wire of 35 kN on a 15.75 kN
    messenger: each pass moves the ends 2.2 times as far) the heights are the fixed point of
    the affine map a pass is, solved. Where both work they agree (to 1e-9 m), and the solved
    shape has every stitch wire's end on the messenger."""
    import catenary_model.fe.statics as st
    d = replace(load_design("seed"), spans=4)
    passes = initial_configuration(d)
    monkeypatch.setattr(st, "_MAX_PASSES", 2)  # solved at once
    solved = initial_configuration(d)
    assert np.max(np.abs(solved.z_messenger - passes.z_messenger)) < 1e-9
    monkeypatch.undo()
    taut = initial_configuration(replace(d, stitch_wire=replace(d.stitch_wire, T=35_000.0)))
    _stitch_ends_on_the_messenger(taut)
    assert np.all(taut.dropper_tension > 0)


def test_a_slack_messenger_is_named_with_its_tension():
    d = replace(load_design("seed"), spans=4)
    with pytest.raises(DesignError, match=r"the messenger \(tension 1000 N, system height 1\.4 m\) lies below the "
                                          r"contact wire there: more messenger tension"):
        initial_configuration(replace(d, messenger=replace(d.messenger, T=1000.0)))
