"""HHT-alpha dynamics of the FE catenary (issue 4, point 4, first part)."""
from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from catenary_model.design import Damping, load_design
from catenary_model.fe_dynamics import FEDynamics
from catenary_model.fe_model import assemble, vertical_stiffness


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
