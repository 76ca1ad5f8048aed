"""Each native FMU against its pythonfmu counterpart, step by step, through fmpy: the same
inputs, the same outputs to 1e-9 of the output's magnitude over the run (measured: about
1e-14 for the catenary, round-off of the same operations in another order), in every input
hold, with changing steps and with loss of contact; and the state serialisation round trip
bit-exact."""
import numpy as np
import pytest


from .support import Driver

TOL = 1e-9


def _catenary_params(sc):
    return dict(next(i for i in sc.instances if i.name == "catenary").parameters)


def _compare(a, b, names, what):
    a, b = np.asarray(a), np.asarray(b)
    scale = np.max(np.abs(a), axis=0)
    err = np.max(np.abs(a - b), axis=0)
    for n, e, s in zip(names, err, scale):
        assert e <= TOL * max(s, 1e-300), f"{what}: {n} differs by {e:.3g} (magnitude {s:.3g})"
    return float(np.max(err / np.maximum(scale, 1e-300)))


def _wire(t):
    """A wire height that makes the head leave the wire and come back (8 Hz, 8 mm)."""
    return 5.3 + 0.008 * np.sin(2 * np.pi * 8 * t) + 0.001 * np.sin(2 * np.pi * 17 * t)


@pytest.mark.parametrize("hold", [0, 1, 2])
@pytest.mark.parametrize("name", ["Pantograph3Mass", "Pantograph2Mass"])
def test_pantograph_native_agrees_with_pythonfmu_through_contact_loss(fmu_dir, native_pantographs, name, hold):
    outs = ["F_contact", "z_head", "dF_contact_dz_wire", "dz_head_dz_wire"]
    runs = []
    for path in (fmu_dir / f"{name}.fmu", native_pantographs[name]):
        d = Driver(path)
        d.init({"F_static": 120.0, "input_interpolation": hold}, {"z_wire": _wire(0.0)})
        rows = [d.reals(outs)]
        for n in range(3000):  # steps of 1 and 1.5 ms alternating
            d.step(1e-3 if n % 2 else 1.5e-3, z_wire=_wire(d.t))
            rows.append(d.reals(outs))
        d.free()
        runs.append(np.array(rows))
    py, nat = runs
    lost = np.mean(py[:, 0] == 0.0)
    assert 0.01 < lost < 0.9, lost  # contact lost and regained, many times
    _compare(py, nat, outs, f"{name} hold {hold}")


@pytest.mark.parametrize("hold", [0, 1, 2])
def test_catenary_native_agrees_with_pythonfmu_step_by_step(fmu_dir, single_scenario, native_single, hold):
    params = {**_catenary_params(single_scenario), "input_interpolation": hold}
    native = next(i.fmu for i in native_single.instances if i.name == "catenary")
    outs = ["z_wire_1", "x_1", "w_1", "z_wire_8", "dz_wire_1_dF_contact_1", "dz_wire_8_dF_contact_1"]
    rng = np.random.default_rng(7)
    forces = 157.3 + 30 * np.sin(np.arange(2500) * 0.05) + 3 * rng.standard_normal(2500)
    runs = []
    for path in (fmu_dir / "CatenaryASM2.fmu", native):
        d = Driver(path)
        d.init(params)
        rows = [d.reals(outs)]
        for n, F in enumerate(forces):  # one pantograph: the step may change (2, 3 and 4 ms)
            d.step((2e-3, 3e-3, 4e-3)[(n // 500) % 3], F_contact_1=F)
            rows.append(d.reals(outs))
        d.free()
        runs.append(np.array(rows))
    py, nat = runs
    assert np.ptp(py[:, 2]) > 1e-3  # the wire really moves
    _compare(py, nat, outs, f"CatenaryASM2 hold {hold}")


def _state_round_trip(path, params, inputs, step_inputs, h, n1=200, n2=100):
    """Steps n1, saves and serialises the state, steps n2 more; then restores the
    deserialised state (in this instance and in a fresh one) and steps the same n2 again."""
    outs_of = None
    a = Driver(path, "a")
    a.init(params, inputs)
    for k in range(n1):
        a.step(h, **step_inputs(k))
    st = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(st)
    a.fmu.freeFMUstate(st)
    outs_of = [n for n, v in a.vars.items() if v.causality == "output"]

    def go(d):
        d.t = n1 * h
        rows = []
        for k in range(n1, n1 + n2):
            d.step(h, **step_inputs(k))
            rows.append(d.reals(outs_of))
        return np.array(rows)

    first = go(a)
    st = a.fmu.deSerializeFMUstate(blob)
    assert bytes(a.fmu.serializeFMUstate(st)) == bytes(blob)  # deserialise . serialise = identity
    a.fmu.setFMUstate(st)
    again = go(a)
    a.fmu.freeFMUstate(st)
    b = Driver(path, "b")
    b.init(params, inputs)
    st = b.fmu.deSerializeFMUstate(blob)
    b.fmu.setFMUstate(st)
    b.fmu.freeFMUstate(st)
    fresh = go(b)
    a.free()
    b.free()
    return first, again, fresh, len(blob)


def test_pantograph_state_serialisation_round_trips_bit_exactly(native_pantographs):
    first, again, fresh, size = _state_round_trip(
        native_pantographs["Pantograph3Mass"], {"input_interpolation": 2}, {"z_wire": _wire(0.0)},
        lambda k: {"z_wire": _wire(k * 1e-3)}, 1e-3)
    assert np.array_equal(first, again) and np.array_equal(first, fresh)
    assert np.any(first[:, 0] == 0.0)  # the restored stretch has contact loss in it
    assert size > 0


def test_catenary_state_serialisation_round_trips_bit_exactly(single_scenario, native_single):
    native = next(i.fmu for i in native_single.instances if i.name == "catenary")
    first, again, fresh, size = _state_round_trip(
        native, {**_catenary_params(single_scenario), "input_interpolation": 2}, {},
        lambda k: {"F_contact_1": 157.3 + 20 * np.sin(0.07 * k)}, 4e-3)
    assert np.array_equal(first, again) and np.array_equal(first, fresh)
    assert size > 0
