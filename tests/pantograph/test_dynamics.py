"""Pantograph time integration: statics, exactness, receptance, loss of contact, state."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pantograph_model import LumpedPantograph, PantographDynamics, PantographParameters

P = PantographParameters(F_static=157.3)


def test_starts_in_static_contact_carrying_the_static_force():
    d = PantographDynamics(P, z_wire0=5.3)
    F, zh = d.outputs()
    assert F == 157.3 and zh == pytest.approx(5.3 + 157.3 / 5e4)
    for _ in range(1000):
        d.set_inputs([5.3])
        F, zh = d.step(1e-3)
    assert F == pytest.approx(157.3, abs=1e-9)


def test_exact_between_switches_against_an_ode_solver():
    """A wire moving slowly (always in contact): the exact stepping equals a tight RK45."""
    d = PantographDynamics(P, z_wire0=5.3, hold="foh")
    zw = lambda t: 5.3 + 0.002 * np.sin(2 * np.pi * 3 * t) + 0.0003 * np.sin(2 * np.pi * 11 * t)  # noqa: E731
    h, n = 1e-3, 2000
    out = []
    for k in range(1, n + 1):
        d.set_inputs([zw(k * h)])
        out.append(d.step(h)[0])
    # reference: the same ODE with the wire height interpolated linearly between samples
    A, B = d._A[True], d._B[True]
    ts = np.arange(n + 1) * h
    zs = zw(ts)
    rhs = lambda t, x: A @ x + B[:, 0] * (np.interp(t, ts, zs) - 5.3)  # noqa: E731
    sol = solve_ivp(rhs, (0, n * h), np.zeros(6), t_eval=ts[1:], method="DOP853", rtol=1e-13,
                    atol=1e-16, max_step=h / 2)
    F_ref = 157.3 + 5e4 * (sol.y[0] - (zs[1:] - 5.3))
    assert min(out) > 0  # never lost contact: one linear regime
    assert np.max(np.abs(np.array(out) - F_ref)) < 1e-6  # N; k_h times ~2e-11 m of ODE-solver error


def test_harmonic_response_on_a_rigid_wire_is_minus_Z_over_Hp():
    h, f, Z = 2e-4, 4.0, 1e-3
    d = PantographDynamics(P, z_wire0=5.3, hold="foh")
    n = int(40 / h)
    t = np.arange(1, n + 1) * h
    F = np.empty(n)
    for k in range(n):
        d.set_inputs([5.3 + Z * np.cos(2 * np.pi * f * t[k])])
        F[k] = d.step(h)[0]
    sel = t > 25
    amp = 2 * np.mean((F[sel] - 157.3) * np.exp(-2j * np.pi * f * t[sel]))
    ref = -Z / LumpedPantograph(P).receptance(2 * np.pi * f)
    assert abs(amp / ref - 1) < 2e-3  # transient of the 0.3 Hz roof mode, decayed to ~1e-3


def test_loss_of_contact_and_recontact():
    """The wire jumps up 10 cm: the head leaves it (F = 0), then comes back into contact."""
    d = PantographDynamics(P, z_wire0=5.3)
    Fs, contact = [], []
    for k in range(4000):
        d.set_inputs([5.4 if k > 100 else 5.3])
        Fs.append(d.step(5e-4)[0])
        contact.append(d.in_contact)
    Fs = np.array(Fs)
    assert Fs.min() == 0.0 and np.all(Fs >= 0)
    lost = np.flatnonzero(~np.array(contact))
    assert lost.size > 0 and contact[-1]
    assert Fs[-1] > 0


def test_switch_is_located_inside_the_step():
    """Halving the step changes the response after a contact loss only a little: the switch
    time is found by bisection, not rounded to the step."""
    def run(h):
        d = PantographDynamics(P, z_wire0=5.3, hold="foh")
        out = {}
        for k in range(1, int(0.5 / h) + 1):
            t = k * h
            d.set_inputs([5.3 + 0.08 * min(1.0, t / 0.05)])
            F, zh = d.step(h)
            out[round(t, 6)] = zh
        return out
    a, b = run(1e-3), run(5e-4)
    assert max(abs(a[t] - b[t]) for t in a) < 1e-5


def test_state_restore_exact():
    d = PantographDynamics(P, z_wire0=5.3)
    rng = np.random.default_rng(0)
    for _ in range(300):
        d.set_inputs([5.3 + rng.normal(0, 0.01)])
        d.step(1e-3)
    s = d.get_state()
    u = 5.3 + rng.normal(0, 0.01, 200)
    a = [d.set_inputs([x]) or d.step(1e-3) for x in u]
    d.set_state(s)
    b = [d.set_inputs([x]) or d.step(1e-3) for x in u]
    assert np.array_equal(np.array(a), np.array(b))


def test_bad_step_and_input():
    d = PantographDynamics(P, z_wire0=5.3)
    with pytest.raises(Exception, match="step size must be > 0"):
        d.step(0.0)
    with pytest.raises(Exception, match="not finite"):
        d.set_inputs([np.nan])


@pytest.mark.parametrize("hold, p", [("foh", lambda t: 5.3 + 0.02 * t),
                                     ("quadratic", lambda t: 5.3 + 0.02 * t - 0.05 * t * t)])
def test_steps_of_any_size_integrate_a_held_polynomial_exactly(hold, p):
    """In contact the motion is linear and each step exact for the input the hold
    reconstructs, which after the warm-up is the polynomial whatever the steps: runs with
    different steps to the same time end in the same state (to rounding)."""
    from dataclasses import replace

    from pantograph_model import SEED_PANTOGRAPH, SEED_UPLIFT
    params = replace(SEED_PANTOGRAPH, F_static=SEED_UPLIFT)
    ends = []
    for steps in ([1e-3] * 40, [2e-3, 5e-4, 5e-4, 1e-3] * 10, [5e-4] * 20 + [2e-3] * 15):
        P = PantographDynamics(params, z_wire0=5.3, hold=hold)
        t = 0.0
        for h in [1e-3] * 10 + steps:
            t += h
            P.set_inputs([p(t)])
            y = P.step(h)
        assert P.in_contact
        ends.append((t, y))
    for t, y in ends[1:]:
        assert abs(t - ends[0][0]) < 1e-12
        np.testing.assert_allclose(y, ends[0][1], rtol=1e-10)
