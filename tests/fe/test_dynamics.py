"""HHT-alpha dynamics of the FE catenary."""
from dataclasses import replace

import numpy as np
import pytest

from catenary_model.fe.design import Damping, load_design
from catenary_model.fe.dynamics import FEDynamics
from catenary_model.fe.assembly import assemble, vertical_stiffness


@pytest.fixture(scope="module")
def small():
    """Three spans of the seed line (the middle span is interior)."""
    return assemble(replace(load_design("seed"), spans=3))


def _energy(D):
    M, K = D.model.M, D.model.K
    return 0.5 * D.vel @ (M @ D.vel) + 0.5 * D.u @ (K @ D.u)


def test_starts_in_static_equilibrium(small):
    x0 = 65 + 32.5
    D = FEDynamics(small, x0=x0, initial_forces=[150.0])
    f = D._load(0.0, [150.0])
    assert np.allclose(small.K @ D.u, f, atol=1e-9 * np.abs(f).max())
    for _ in range(200):  # the same force at the same place: nothing moves
        D.set_inputs([150.0])
        D.step(1e-3)
    assert np.max(np.abs(D.vel)) < 1e-9 and D.outputs()[0] == pytest.approx(150.0 / vertical_stiffness(small, [x0])[0], rel=1e-9)


def test_trapezoidal_rule_conserves_energy(small):
    """alpha = 0 (beta = 1/4, gamma = 1/2) without damping: a released wire keeps its energy
    (a small force: no dropper goes slack, so the system is linear)."""
    model = replace(small, design=replace(small.design, damping=Damping(0.0, 0.0)))
    D = FEDynamics(model, x0=97.5, initial_forces=[5.0], hht={"alpha": 0.0, "beta": 0.25, "gamma": 0.5})
    D.set_inputs([0.0])
    D.step(1e-3)
    E0 = _energy(D)
    for _ in range(1500):
        D.set_inputs([0.0])
        D.step(1e-3)
        assert not D.slack.any()
    assert _energy(D) == pytest.approx(E0, rel=1e-9)


def test_hht_dissipates(small):
    model = replace(small, design=replace(small.design, damping=Damping(0.0, 0.0)))
    D = FEDynamics(model, x0=97.5, initial_forces=[5.0])  # the paper's alpha = -0.05
    D.set_inputs([0.0])
    D.step(1e-3)
    E0 = _energy(D)
    for _ in range(1500):
        D.set_inputs([0.0])
        D.step(1e-3)
    assert _energy(D) < 0.999 * E0


def test_no_dropper_in_compression_when_the_wire_is_pushed_up(small):
    D = FEDynamics(small, x0=97.5, initial_forces=[100.0])
    seen_slack = 0
    for _ in range(600):
        D.set_inputs([700.0])
        D.step(1e-3)
        T = D.dropper_tension()
        assert T.min() >= 0.0
        seen_slack = max(seen_slack, int(D.slack.sum()))
    assert seen_slack > 0  # the test pushes hard enough to slacken droppers


def test_a_moving_load_runs_along_the_wire(small):
    v = 300 / 3.6
    D = FEDynamics(small, v=v, x0=20.0, initial_forces=[157.3])
    w = []
    for _ in range(1500):  # 125 m
        D.set_inputs([157.3])
        w.append(D.step(1e-3)[0])
    assert D.positions(D.time)[0] == pytest.approx(20.0 + v * 1.5)
    assert 0.02 < np.mean(w) < 0.12 and np.all(np.isfinite(w))


def _reference_hht_with_slack(model, x0, F0, F1, n_steps, h=1e-3, hht=None):
    """Independent plain implementation: HHT-alpha in (u, v, a) form, the slack droppers'
    stiffness, damping and static tension taken out of freshly assembled sparse matrices, a
    direct sparse solve per trial active set (no Woodbury, no local windows, no caching)."""
    import scipy.sparse as sp
    from catenary_model.fe import HHT_PAPER
    c = {**HHT_PAPER, **(hht or {})}
    al, be, ga = c["alpha"], c["beta"], c["gamma"]
    M, K = model.M.tocsc(), model.K.tocsc()
    aR, bR = model.design.damping.alpha, model.design.damping.beta
    n = model.n_dof
    D = FEDynamics(model, h=h, x0=x0, initial_forces=[F0])  # only for its load vector and u(0)
    f = D._load(0.0, [F1])
    dd, k, T0 = model.dropper_dofs, model.dropper_k, model.config.dropper_tension
    B = sp.lil_matrix((n, dd.shape[0]))
    for j, (ci, ti) in enumerate(dd):
        if ci >= 0:
            B[ci, j] = 1.0
        if ti >= 0:
            B[ti, j] = -1.0
    B = B.tocsc()

    def internal(u, v, S):  # C v + K u with the slack droppers' part replaced by their lost T0
        Ks = K - B[:, S] @ sp.diags(k[S]) @ B[:, S].T
        return aR * (M @ v) + bR * (Ks @ v) + Ks @ u + B[:, S] @ T0[S], Ks

    u, v, a = D.u.copy(), np.zeros(n), np.zeros(n)
    S = np.zeros(dd.shape[0], dtype=bool)
    f_old = D._load(0.0, [F0])
    for _ in range(n_steps):
        ahat = (u + h * v) / (be * h**2) + (0.5 - be) / be * a
        vhat = ga / (be * h) * (u + h * v) + ga * h * (0.5 - be) / be * a - v - h * (1 - ga) * a
        g_old, _ = internal(u, v, np.flatnonzero(S))
        S_new = S.copy()
        for _ in range(20):
            idx = np.flatnonzero(S_new)
            Ks = K - B[:, idx] @ sp.diags(k[idx]) @ B[:, idx].T
            Cs = aR * M + bR * Ks
            A = M / (be * h**2) + (1 + al) * (ga / (be * h) * Cs + Ks)
            rhs = ((1 + al) * f - al * f_old + M @ ahat + (1 + al) * (Cs @ vhat)
                   - (1 + al) * (B[:, idx] @ T0[idx]) + al * g_old)
            u_new = sp.linalg.spsolve(A.tocsc(), rhs)
            v_new = ga / (be * h) * u_new - vhat
            T = T0 - k * (B.T @ (u_new + bR * v_new))  # the rope's force, with its damping
            nxt = T < -1e-9 * T0
            if np.array_equal(nxt, S_new):
                break
            S_new = nxt
        a_new = u_new / (be * h**2) - ahat
        v = ga / (be * h) * u_new - vhat
        u, a, S, f_old = u_new, a_new, S_new, f
    return u, S


def test_slack_droppers_match_a_plain_direct_implementation():
    """The Woodbury/local-window step with slackening droppers against the plain implementation
    above (700 N push from 100 N: droppers go slack and come back); agreement to 1e-9 of the
    displacement (measured 5e-12, after 150 steps with 3 droppers slack)."""
    model = assemble(replace(load_design("seed"), spans=3), mesh_size=0.5)
    D = FEDynamics(model, x0=97.5, initial_forces=[100.0])
    n = 150
    for _ in range(n):
        D.set_inputs([700.0])
        D.step(1e-3)
    u_ref, S_ref = _reference_hht_with_slack(model, 97.5, 100.0, 700.0, n)
    assert S_ref.any() and np.array_equal(D.slack, S_ref)
    assert np.abs(D.u - u_ref).max() < 1e-9 * np.abs(u_ref).max()


def test_a_step_change_keeps_the_motion_and_refactorises_once():
    """Changing the step re-expresses the Newmark predictors: displacement, velocity and
    acceleration are those before the change; each step size is factorised once; a state
    saved at one step size and restored at another goes on with its own."""
    m = assemble(load_design("uniform_string"), 1.0)
    D = FEDynamics(m, h=1e-3, v=50.0, x0=100.0, initial_forces=[100.0])
    for k in range(30):
        D.set_inputs([100 + 30 * np.sin(k / 4)])
        D.step(1e-3)
    s = D.get_state()
    u, v, a = D.u.copy(), D.vel.copy(), D.acc.copy()
    D._change_step(5e-4)
    np.testing.assert_allclose(D.vel, v, rtol=0, atol=1e-12 * np.abs(v).max())
    np.testing.assert_allclose(D.acc, a, rtol=0, atol=1e-10 * np.abs(a).max())
    assert np.array_equal(D.u, u)
    D.set_inputs([120.0])
    D.step(5e-4)
    lu = D._lu
    D.set_state(s)
    assert D.h == 1e-3 and D._lu is not lu
    D.step(5e-4)
    assert D._lu is lu  # made once


def test_halving_the_step_converges_at_second_order():
    """HHT with alpha < 0 is second order: steps of 1 ms, of 0.5 ms and a mix of the two
    (the scheme changing every other step) all approach the 0.125 ms result (RMS over the
    whole millisecond instants of 0.2 s), the fixed steps by a factor 4 (3-5 asked), the mix
    in between them."""
    m = assemble(load_design("uniform_string"), 1.0)

    def run(steps):
        D = FEDynamics(m, h=steps[0], v=50.0, x0=100.0, initial_forces=[100.0])
        ticks, out = 0, {}
        for h in steps:
            ticks += round(h / 1.25e-4)
            t = ticks * 1.25e-4
            D.set_inputs([100 + 40 * np.sin(2 * np.pi * 4 * t)])
            w = D.step(h)[0]
            if ticks % 8 == 0:
                out[ticks] = w
        return np.array([out[k] for k in sorted(out)])
    ref = run([1.25e-4] * 1600)
    e1 = np.sqrt(np.mean((run([1e-3] * 200) - ref) ** 2))
    e2 = np.sqrt(np.mean((run([5e-4] * 400) - ref) ** 2))
    em = np.sqrt(np.mean((run([1e-3, 5e-4, 5e-4] * 100) - ref) ** 2))
    assert 3.0 < e1 / e2 < 5.0
    assert e2 < em < e1
