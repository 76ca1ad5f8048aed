"""Catenary design files: presets load, values check, errors name the key."""
import pytest

from catenary_model.fe.design import PRESETS, DesignError, design_from_dict, load_design

SEED_SPACING = [6, 9.48, 8.7, 8.32, 8.32, 8.7, 9.48, 6]  # Table A.3


def test_presets_load():
    for name in PRESETS:
        d = load_design(name)
        assert d.name == name and d.length == d.spans * d.span_length
        assert d.provenance


def test_seed_is_the_papers_line():
    d = load_design("seed")
    assert (d.spans, d.span_length, d.dropper_count) == (30, 65.0, 7)
    assert d.dropper_spacing() == pytest.approx(SEED_SPACING, abs=1e-9)
    assert sum(d.dropper_spacing()) == pytest.approx(65.0)
    cw, m = d.contact_wire, d.messenger
    assert cw.T == 31_500 and m.T == 15_750 and d.stitch_wire.T == 3_500
    assert cw.mass_per_length == pytest.approx(9160 * 150e-6) and cw.EI == pytest.approx(1.1e11 * 2170e-12)
    assert m.mass_per_length == pytest.approx(9114 * 94.8e-6)
    assert d.droppers.EA == pytest.approx(1.1e11 * 10e-6)
    assert (d.damping.alpha, d.damping.beta) == (0.0125, 1e-4)
    assert d.messenger_support_stiffness == 1.7e4 and d.stitch_wire.length == 23.0  # calibrated


def test_uniform_string_is_asm2():
    d = load_design("uniform_string")
    assert d.messenger is None and d.droppers is None
    assert d.foundation.stiffness == 51.15 and d.contact_wire.mass_per_length == 1.4735
    assert d.contact_wire.EI == 0.0


def test_en50318_values_and_provenance():
    d = load_design("en50318_2002")
    assert (d.spans, d.span_length, d.dropper_count, d.system_height) == (10, 60.0, 9, 1.2)
    assert d.droppers.stiffness == 100_000.0 and d.contact_wire.T == 20_000 and d.messenger.EI == 131.7
    assert "secondary" in " ".join(d.provenance)


def _seed_dict():
    import tomllib
    from catenary_model.fe.design import DESIGN_DIR
    return tomllib.loads((DESIGN_DIR / "seed.toml").read_text())


@pytest.mark.parametrize("edit,message", [
    (lambda d: d["droppers"].__setitem__("positions", [6.0, 70.0]), "dropper 2 at 70 m lies outside its span (0, 65) m"),
    (lambda d: d["droppers"].__setitem__("positions", [20.0, 10.0]), "must increase along the span"),
    (lambda d: d.__setitem__("system_height", 0.0), "the messenger lies below the contact wire"),
    (lambda d: d["contact_wire"].__setitem__("T", -5.0), "[contact_wire]: 'T' must be > 0 (got -5)"),
    (lambda d: d["messenger"].pop("A"), "[messenger]: missing ['A']"),
    (lambda d: d.__setitem__("spanz", 3), "unknown key(s) ['spanz']"),
    (lambda d: d.__setitem__("spans", 0), "'spans' must be an integer in [1, 1000] (got 0)"),
    (lambda d: d["stitch_wire"].__setitem__("length", 8.0), "does not reach the droppers nearest the supports"),
    (lambda d: d.pop("droppers") and d.pop("stitch_wire"), "a messenger needs droppers"),
    (lambda d: d["damping"].__setitem__("beta", "big"), "[damping]: 'beta' must be a number"),
])
def test_bad_designs_are_named(edit, message):
    d = _seed_dict()
    edit(d)
    with pytest.raises(DesignError) as exc:
        design_from_dict(d, "seed.toml")
    assert message in str(exc.value)


def test_unknown_preset_and_missing_file(tmp_path):
    with pytest.raises(DesignError, match="presets are"):
        load_design("seedy")
    with pytest.raises(DesignError, match="does not exist"):
        load_design(tmp_path / "nope.toml")
