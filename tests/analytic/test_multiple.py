"""N pantographs in the closed form: Eqs. 24-30 with the N x N receptances of the contact
points (``multiple_contact_forces``), its limits (two pantographs: Cramer's rule of Eq. 30;
far apart: N single ones), the interference of each on each, and the command line."""
import json

import numpy as np
import pytest

import catenary_model as cm
from orchestrator.apps.cli import main
from pantograph_model import EN50318_PANTOGRAPH, LumpedPantograph

SEED = cm.SEED_ASM2
HP = LumpedPantograph()
V = 300 / 3.6


@pytest.fixture(scope="module")
def profile():
    amps = {1: 0.6e-3, 2: 0.4e-3 * np.exp(1j), 7: 3e-3 * np.exp(0.4j), 8: 2.5e-3 * np.exp(-1.1j),
            13: 1.2e-3 * np.exp(0.7j), 15: 0.4e-3 * np.exp(2j)}
    return cm.harmonic_profile(65.0, amps, mean=5.3, samples=650)


def test_two_pantographs_are_eq30(profile):
    """The N x N solve at N = 2 is Cramer's rule of Eq. 30 (double_contact_forces): to round-off."""
    res = cm.steady_contact_forces(profile, V, SEED, HP, offsets=(37.0, 0.0))
    F1, F2 = cm.double_contact_forces(res.Z, res.omega, V, 37.0, SEED, HP)
    scale = np.abs(res.F).max()
    assert np.abs(res.F - np.vstack([F1, F2])).max() < 1e-13 * scale
    assert res.labels == ("leading", "trailing") and res.separation == 37.0
    assert np.array_equal(cm.steady_contact_forces(profile, V, SEED, HP, separation=37.0).F, res.F)


def test_one_pantograph_is_eq43(profile):
    res = cm.steady_contact_forces(profile, V, SEED, HP, offsets=(0.0,))
    assert np.array_equal(res.F[0], cm.single_contact_force(res.Z, res.omega, V, SEED, HP))


def test_different_pantographs_two_by_two(profile):
    """Each pantograph its own receptance: the 2 x 2 system solved by hand."""
    Hb = LumpedPantograph(EN50318_PANTOGRAPH)
    res = cm.steady_contact_forces(profile, V, SEED, [HP, Hb], offsets=(50.0, 0.0))
    h11, h12, h21 = cm.receptances(res.omega, V, 50.0, SEED)
    a11, a22 = -HP(res.omega) - h11, -Hb(res.omega) - h11
    Z2 = res.Z
    Z1 = Z2 * np.exp(1j * res.omega * 50.0 / V)
    det = a11 * a22 - h12 * h21
    ref = np.vstack([(Z1 * a22 + h12 * Z2) / det, (a11 * Z2 + h21 * Z1) / det])
    assert np.abs(res.F - ref).max() < 1e-13 * np.abs(ref).max()
    same = cm.steady_contact_forces(profile, V, SEED, [HP, HP], offsets=(50.0, 0.0))
    assert np.allclose(same.F, cm.steady_contact_forces(profile, V, SEED, HP, offsets=(50.0, 0.0)).F,
                       rtol=0, atol=1e-13 * np.abs(same.F).max())


@pytest.mark.parametrize("n", [3, 4, 6])
def test_far_apart_pantographs_decouple(profile, n):
    """Pantographs 1000 km apart: each is a single pantograph seeing z0 shifted by its
    offset, F_i = F_single exp(i Omega d_i / v), to 1e-10 of its largest force. The waves
    between them decay as exp(-|Im k| d); the slowest, behind the load at the first span
    harmonic, has |Im k| = 5.8e-5 1/m: 100 km apart they still couple at 5e-5."""
    d = tuple(1e6 * (n - 1 - i) for i in range(n))
    res = cm.steady_contact_forces(profile, V, SEED, HP, offsets=d)
    single = cm.steady_contact_forces(profile, V, SEED, HP).F[0]
    for i, di in enumerate(d):
        ref = single * np.exp(1j * res.omega * di / V)
        err = np.abs(res.F[i] - ref).max() / np.abs(ref).max()
        assert err < 1e-10, (i, err)
    assert np.allclose(res.sigma, res.sigma[0], rtol=1e-10)


def test_interference_decomposes_each_force(profile):
    """F_i = Kp_i Z_i + sum_j I_ij (row i of the N-point Eqs. 24-25), to round-off; the
    interference of a pantograph on itself is 0, and the matrix's coupled sigma is the result's."""
    d = (111.0, 74.0, 37.0, 0.0)
    res = cm.steady_contact_forces(profile, V, SEED, HP, offsets=d)
    I = cm.interference_forces(res.F, res.omega, V, d, SEED, HP)
    kp = cm.dynamic_stiffness(res.omega, V, SEED, HP)
    for i, di in enumerate(d):
        single = kp * res.Z * np.exp(1j * res.omega * di / V)
        assert np.abs(single + I[i].sum(axis=0) - res.F[i]).max() < 1e-12 * np.abs(res.F).max()
        assert not I[i, i].any()
    m = cm.interference_matrix(res, SEED, HP)
    assert np.allclose(m["sigma_coupled_N"], res.sigma, rtol=1e-14)
    s = np.array(m["sigma_interference_N"])
    assert s.shape == (4, 4) and np.all(np.diag(s) == 0) and np.all(s[~np.eye(4, dtype=bool)] > 0)
    # waves travel backwards further than forwards: the trailing one feels the leading one most
    assert s[3, 0] > s[0, 3]


def test_sigma_vs_speed_with_offsets(profile):
    d = (80.0, 45.0, 0.0)
    speeds = np.array([200, 250, 300]) / 3.6
    curve = cm.sigma_vs_speed(profile, speeds, SEED, HP, offsets=d)
    assert curve.shape == (3, 3)
    for k, v in enumerate(speeds):
        np.testing.assert_allclose(curve[:, k], cm.steady_contact_forces(profile, v, SEED, HP, offsets=d).sigma,
                                   rtol=1e-12)


@pytest.mark.parametrize("offsets,message", [
    ((37.0, 74.0, 0.0), "parameter 'offsets' must be strictly decreasing, pantograph 1 leading (got [37.0, 74.0, 0.0])"),
    ((74.0, 37.0), "parameter 'offsets' must end with 0, the trailing pantograph's own offset (got [74.0, 37.0])"),
    ((), "parameter 'offsets' must list one distance per pantograph (got none)"),
    ((np.nan, 0.0), "parameter 'offsets' must be finite distances [m] (got [nan, 0.0])"),
])
def test_bad_offsets(profile, offsets, message):
    with pytest.raises(cm.ParameterError) as exc:
        cm.steady_contact_forces(profile, V, SEED, HP, offsets=offsets)
    assert str(exc.value) == message


def test_contact_offsets_of_the_fmu_parameters():
    assert cm.contact_offsets(1, 200.0) == (0.0,)
    assert cm.contact_offsets(2, 200.0) == (200.0, 0.0)
    assert cm.contact_offsets(4, 37.0) == (111.0, 74.0, 37.0, 0.0)
    assert cm.contact_offsets(3, 0.0, "90; 20, 0") == (90.0, 20.0, 0.0)
    with pytest.raises(cm.ParameterError, match=r"^parameter 'offsets' must list 3 distances, one per pantograph"):
        cm.contact_offsets(3, 1.0, "20, 0")
    with pytest.raises(cm.ParameterError, match=r"^parameter 'L' must be in \(0, 5000\] m for 3 pantographs, the "
                                                r"leading one at most 10000 m ahead \(got 0\)$"):
        cm.contact_offsets(3, 0.0)
    with pytest.raises(cm.ParameterError, match=r"^parameter 'L' must be in \(0, 10000\] m .*\(got 1e\+300\)$"):
        cm.contact_offsets(2, 1e300)
    with pytest.raises(cm.ParameterError, match=r"^parameter 'offsets' must be distances of at most 10000 m"):
        cm.contact_offsets(2, 0.0, "1e300, 0")
    with pytest.raises(cm.ParameterError, match=r"^parameter 'Hp' must be one receptance or one per pantograph \(3\)"):
        cm.multiple_contact_forces(1e-3, 10.0, V, (2.0, 1.0, 0.0), SEED, [HP, HP])


def _cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_steady_n_pantographs(capsys):
    code, out, _ = _cli(capsys, "analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3", "--harmonic",
                        "8:2.5:110", "--offsets", "111", "74", "37", "0", "--json")
    assert code == 0
    o = json.loads(out)
    assert o["pantographs"] == 4 and o["offsets_m"] == [111.0, 74.0, 37.0, 0.0]
    assert [s["pantograph"] for s in o["statistics"]] == [f"pantograph {i}" for i in range(1, 5)]
    assert np.array(o["interference"]["sigma_interference_N"]).shape == (4, 4)
    code, out2, _ = _cli(capsys, "analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3", "--harmonic",
                         "8:2.5:110", "--pantographs", "4", "--separation-m", "37", "--json")
    assert code == 0 and json.loads(out2)["statistics"] == o["statistics"]
    code, text, _ = _cli(capsys, "analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3",
                         "--pantographs", "3", "--separation-m", "37")
    assert code == 0 and "interference" in text and "pantograph 3" in text


@pytest.mark.parametrize("args,message", [
    (("--pantographs", "3"), "--separation-m or --offsets is required with --pantographs 3 (valid: > 0 m)"),
    (("--pantographs", "0"), "--pantographs must be in [1, 64] (got 0)"),
    (("--pantographs", "2", "--offsets", "30", "20", "0"), "--offsets must give 2 distances for --pantographs 2"),
    (("--offsets", "0", "30"), "--offsets must end with 0, the trailing pantograph's own offset (got [0.0, 30.0])"),
    (("--offsets", "30", "0", "--separation-m", "30"), "give either --offsets or --separation-m, not both"),
])
def test_cli_steady_bad_arrangements(capsys, args, message):
    code, _, err = _cli(capsys, "analytic", "steady", "--speed-kmh", "300", "--harmonic", "7:3", *args)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
