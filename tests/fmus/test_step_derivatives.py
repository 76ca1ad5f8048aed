"""The FMUs' step-derivative outputs (d<output>_d<input>) against finite differences of
their steps, through fmpy: the state saved, one step with input u and one with u + du from
it. Between contact switches and dropper slackening every model is linear in its inputs,
so the difference quotient is the derivative up to rounding: the outputs (~5 m) carry
~1e-15 m of it, against a change of ~3e-7 m per newton for the catenaries (du = 1 N) and
~5e-4 N per micrometre for the pantographs (du = 1e-6 m), so 1e-6 relative is ample and
a derivative of the wrong step, hold or point is off by far more (tens of percent)."""
import numpy as np
import pytest

from orchestrator.fmi import FmuInstance
from pcosim_base.stepping import step_derivative_name

H = 1e-3
REL = 1e-6


def _start(path, params, inputs, drive, steps=40):
    inst = FmuInstance("d", path)
    inst.enter_initialization(0.0)
    inst.set_parameters(params)
    inst.exit_initialization()
    _, set_ = inst.real_accessor(inputs)
    t = 0.0
    for k in range(steps):  # a history of varying inputs, so that every hold mode has one
        set_(drive(k))
        inst.do_step(t, H)
        t += H
    return inst, set_, t


def _check(inst, set_, t, inputs, outputs, u, du):
    get, _ = inst.real_accessor(outputs)
    get_d, _ = inst.real_accessor([step_derivative_name(o, i) for o in outputs for i in inputs])
    s = inst.get_state()
    set_(u)
    inst.do_step(t, H)
    y0 = np.array(get())
    J = np.array(get_d()).reshape(len(outputs), len(inputs))
    fd = np.empty_like(J)
    for j in range(len(inputs)):
        inst.set_state(s)
        uj = list(u)
        uj[j] += du
        set_(uj)
        inst.do_step(t, H)
        fd[:, j] = (np.array(get()) - y0) / du
    inst.free_state(s)
    inst.close()
    assert np.abs(J).max() > 0
    np.testing.assert_allclose(J, fd, rtol=REL, atol=REL * np.abs(J).max())
    return J


def _ports(n: int):
    """Inputs and outputs of a catenary's first n + 1 ports (one more than its points), the
    forces driven and the step's forces."""
    k = n + 1
    inputs = [f"F_contact_{i + 1}" for i in range(k)]
    outputs = [f"z_wire_{i + 1}" for i in range(k)]
    drive = lambda j: [150 + (20 - 3 * i) * np.sin(j / (5 + i)) for i in range(k)]  # noqa: E731
    return inputs, outputs, drive, [160.0 - 5 * i for i in range(k)]


def _cases(interps):
    """(n, interp): one and two points with every hold, three with the first (the others slow)."""
    return [(n, i) for n in (1, 2) for i in interps] + [(3, interps[0])] + [
        pytest.param(3, i, marks=pytest.mark.slow) for i in interps[1:]]


@pytest.mark.parametrize("n,interp", _cases([0, 1, 2]))
def test_catenary_asm2(fmu_dir, n, interp):
    inputs, outputs, drive, u = _ports(n)
    J = _check(*_start(fmu_dir / "CatenaryASM2.fmu", {"n_pantographs": n, "L": 40.0, "input_interpolation": interp},
                       inputs, drive), inputs, outputs, u, 1.0)
    # the port beyond the n points repeats the trailing point; its force acts nowhere
    assert np.array_equal(J[n], J[n - 1]) and np.all(J[:, n] == 0.0)


@pytest.mark.parametrize("n,interp", _cases([0, 2]))
def test_catenary_fe(fmu_dir, short_design, n, interp):
    inputs, outputs, drive, u = _ports(n)
    params = {"design": str(short_design), "x_start": 70.0, "F_mean": 150.0, "n_pantographs": n,
              "L": 30.0, "input_interpolation": interp}
    J = _check(*_start(fmu_dir / "CatenaryFE.fmu", params, inputs, drive), inputs, outputs, u, 1.0)
    assert np.array_equal(J[n], J[n - 1]) and np.all(J[:, n] == 0.0)


@pytest.mark.parametrize("interp", [0, 1, 2])
@pytest.mark.parametrize("fmu", ["Pantograph3Mass", "Pantograph2Mass"])
def test_pantographs(fmu_dir, fmu, interp):
    J = _check(*_start(fmu_dir / f"{fmu}.fmu", {"input_interpolation": interp}, ["z_wire"],
                       lambda k: [5.3 + 1e-3 * np.sin(k / 5)]),
               ["z_wire"], ["F_contact", "z_head"], [5.3005], 1e-6)
    assert J[0, 0] < 0  # the wire rising relieves the head


def test_pantograph_out_of_contact_has_no_stiffness(fmu_dir):
    inst, set_, t = _start(fmu_dir / "Pantograph3Mass.fmu", {}, ["z_wire"], lambda k: [5.3])
    get, _ = inst.real_accessor(["F_contact", step_derivative_name("F_contact", "z_wire")])
    set_([5.5])  # the wire 20 cm up at once: the head cannot follow within a step
    inst.do_step(t, H)
    F, dF = get()
    inst.close()
    assert F == 0.0 and dF == 0.0
