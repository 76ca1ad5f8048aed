"""The FE catenary verified in co-simulation (CatenaryFE FMU + a pantograph FMU, our master).

1. The ``uniform_string`` preset is ASM2's Eq. 7 discretised (one string on a visco-elastic
   layer, Rayleigh damping C = alpha M + beta K, which is ASM2's (alpha mu + beta k) w_t -
   beta T w_xxt). Co-simulated, it must give the closed form (catenary_model.steady):

   a. on its flat wire, the steady moving-load uplift under the contact force:
      w / F = H11(Omega = 0, v), 21 % above the static 1/k_z at 300 km/h, and the mean force
      the pantograph settles to when the wire rises from the static to the moving deflection;
   b. for a contact-wire height profile z0(x) (span harmonics), the steady contact-force
      harmonics F_n = -Z_n / (Hp + H11(Omega_n, v)) and sigma (Eq. 45). The FE model gives
      the uniform string no height profile (a flat wire at the design height), so z0 is
      added at the pantograph's input by a test-only FMU: for the pantograph and the contact
      force that is the same system as the catenary with z0 as its initial height
      (z_wire = z0(x) + w in both);
   c. the same through the FE model's own profile: the uniform string with ``presag``
      (parabolic, like the catenary designs' pre-sag), its initial contact-wire height.

   The closed form is for an infinite string; the FE line (30 spans, 1950 m) is anchored at
   both ends and so lightly damped that waves radiated by the moving contact come back from
   the anchors with a few newtons: started at x0 = L (c - v) / (2 c), the first reflections
   from both anchors (group velocity <= c = sqrt(T / mu)) reach the pantograph at
   t = L / c = 13.3 s, at any speed; the runs stop before.

2. Mesh convergence of sigma (standard deviation of the contact force, EN 50317 low-pass)
   on the seed line shortened to 8 spans (tests/data/seed_8spans.toml).
"""
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from tests.helpers import TEST_FMUS
from orchestrator.stats import harmonics_of_record

import catenary_model as cm
from catenary_model.fe.design import load_design
from catenary_model.fe.assembly import assemble
from catenary_model.analytic.receptance import H11
from orchestrator.build import FmuSpec, build_fmu
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario
from pantograph_model import LumpedPantograph, PantographParameters
from orchestrator.shipped import SCENARIO_DIR

DATA = Path(__file__).resolve().parents[1] / "data"
FE_SINGLE = SCENARIO_DIR / "fe_single.toml"
ASM2 = cm.SEED_ASM2  # the uniform_string preset's T, k, mu, alpha, beta
C_WAVE = math.sqrt(ASM2.T / ASM2.mu)  # 146.2 m/s
LINE = 30 * 65.0  # the uniform_string preset's length [m]
V300 = 300 / 3.6
#: the shipped ASM2 scenario's height profile (the shipped asm2_single)
Z0_HARMONICS = "1:0.4:20,2:0.6:-40,3:0.3:75,7:3.0:0,8:2.5:110,14:0.5:-60,15:0.4:30"


def f_mean(vk: float) -> float:
    """Largest mean contact force at vk km/h (Eq. 41)."""
    return 0.00097 * vk**2 + 70.0


def reflection_free_start(v: float, length: float = LINE) -> tuple[float, float]:
    """(x0, t): the start from which the first reflections from both anchors arrive together, at t."""
    x0 = length * (C_WAVE - v) / (2 * C_WAVE)
    return x0, length / C_WAVE


def hann_mean(y):
    w = np.hanning(y.size)
    return float(np.sum(w * y) / np.sum(w))


def fe_scenario(design, *, x_start, stop, mesh, vk=300.0, pantograph_fmu=None, pantograph_params=None,
                window=None):
    """The shipped fe_single with another design, start, speed, mesh; iterative coupling at
    1 ms whatever the shipped scenario says."""
    v = vk / 3.6
    sc = load_scenario(FE_SINGLE)
    over = {"catenary.design": str(design), "catenary.x_start": x_start, "catenary.speed": v,
            "catenary.F_mean": f_mean(vk), "pantograph.F_static": f_mean(vk), "catenary.mesh_size": mesh}
    for k, val in (pantograph_params or {}).items():
        over[f"pantograph.{k}"] = val
    if pantograph_fmu is not None:  # the profiled pantograph also needs the contact position
        insts = tuple(replace(i, fmu=str(pantograph_fmu)) if i.name == "pantograph" else i for i in sc.instances)
        conns = sc.connections + (replace(sc.connections[0], source="catenary.x_1", target="pantograph.x_contact"),)
        sc = replace(sc, instances=insts, connections=conns)
    sc = sc.with_parameters(over).with_run(stop_time=stop, step=0.001, algorithm="iterative", error_estimate=False)
    if window is not None:
        sc = replace(sc, evaluation=replace(sc.evaluation, start=window[0], end=window[1]))
    return sc


# --- 1a. the steady moving-load uplift on the flat uniform string ------------------------------------

def test_uniform_string_steady_uplift_is_the_closed_forms(fmu_dir):
    """The uniform_string preset (mesh 0.25 m) and the Pantograph3Mass FMU at 300 km/h,
    iterative coupling at 1 ms, 8 s from the reflection-free start; Hann-weighted means over
    2-8 s (the start-up ring, ~10 mm peak to peak at first, averages out).

    - uplift / contact force = H11(0, v) = 4.791e-4 m/N (static: 1/k_z = 3.939e-4 m/N):
      within 2 %; measured -0.036 %;
    - the mean contact force: the pantograph starts in static contact (the wire under F_mean
      at rest), the wire then rises to the moving deflection and the pantograph's soft frame
      spring unloads: F = F_s (Hp(0) + H11(0, 0)) / (Hp(0) + H11(0, v)) = F_s - 1.014 N; the
      change within 2 %; measured -1.019 N (+0.49 %).
    """
    t_wall = time.perf_counter()
    x0, _ = reflection_free_start(V300)
    sc = fe_scenario("uniform_string", x_start=x0, stop=8.0, mesh=0.25)
    res = run_scenario(sc, build_dir=fmu_dir, progress=False)
    assert res.outcome.status == "completed", res.outcome.message
    t, F = res.time, res.data["pantograph.F_contact"]
    w = res.data["catenary.z_wire_1"] - load_design("uniform_string").contact_wire_height  # flat wire
    assert F.min() > 0  # always in contact: the system stays linear
    sel = t >= 2.0
    Fm, wm = hann_mean(F[sel]), hann_mean(w[sel])
    h_v = float(H11(np.array(0.0), V300, ASM2).real)
    h_0 = float(H11(np.array(0.0), 0.0, ASM2).real)
    assert h_0 == pytest.approx(1 / cm.vertical_stiffness(ASM2), rel=1e-9)
    hp0 = float(LumpedPantograph(PantographParameters()).receptance(np.array([0.0]))[0].real)
    Fs = f_mean(300)
    F_pred = Fs * (hp0 + h_0) / (hp0 + h_v)
    err_h = wm / Fm / h_v - 1
    err_dF = (Fm - Fs) / (F_pred - Fs) - 1
    print(f"\n[1a] uniform string, 300 km/h: w/F = {wm / Fm:.5e} m/N, H11(0, v) = {h_v:.5e} "
          f"(static {h_0:.5e}): {100 * err_h:+.3f} %; mean force {Fm:.4f} N, closed form "
          f"{F_pred:.4f} N (change {Fm - Fs:+.4f} vs {F_pred - Fs:+.4f} N: {100 * err_dF:+.2f} %); "
          f"wall {time.perf_counter() - t_wall:.1f} s")
    assert abs(err_h) < 0.02
    assert abs(wm / Fm / h_0 - 1) > 0.15  # the moving deflection, not the static one
    assert abs(err_dF) < 0.02


# --- 1b. contact-force harmonics for a height profile added at the pantograph --------------------------



@pytest.fixture(scope="module")
def profiled_pantograph(tmp_path_factory):
    """The test-only FMU, with the closed form's pantograph (PantographParameters(), which
    is Pantograph3Mass's)."""
    d = tmp_path_factory.mktemp("profiled_pantograph")
    fmu, _ = build_fmu(FmuSpec("ProfiledPantograph3Mass", str(TEST_FMUS / "pcosim_test_profiled_pantograph.py"),
                               ("pantograph_model",)), d)
    return fmu


def _harmonic_errors(res, amps: dict, vk: float, t_start: float):
    """Co-simulated harmonics of the contact force (Hann-weighted least squares over whole
    span harmonics, as the ASM2 checks) against the closed form for the profile ``amps``."""
    v = vk / 3.6
    prof = cm.harmonic_profile(65.0, amps, mean=0.0, samples=max(520, 4 * max(amps) + 8))
    ref = cm.steady_contact_forces(prof, v, ASM2, LumpedPantograph(PantographParameters()))
    sel = res.time >= t_start
    got, _ = harmonics_of_record(res.data["catenary.x_1"][sel], res.data["pantograph.F_contact"][sel],
                                 65.0, ref.n)
    r = ref.F[0]
    big = np.abs(r) > 0.02 * np.abs(r).max()
    amp = np.abs(np.abs(got[big]) / np.abs(r[big]) - 1)
    ph = np.abs(np.angle(got[big] / r[big]))
    sigma = float(np.sqrt(0.5 * np.sum(np.abs(got) ** 2)))
    return ref.n[big], amp, ph, sigma, float(ref.sigma[0])


def _run_profiled(fmu_dir, profiled_pantograph, harmonics: str, vk: float):
    x0, t_free = reflection_free_start(vk / 3.6)
    stop = math.floor(t_free)  # 13 s
    sc = fe_scenario("uniform_string", x_start=x0, stop=float(stop), mesh=0.25, vk=vk,
                     pantograph_fmu=profiled_pantograph,
                     pantograph_params={"z0_harmonics": harmonics, "span_length": 65.0})
    res = run_scenario(sc, build_dir=fmu_dir, progress=False)
    assert res.outcome.status == "completed", res.outcome.message
    assert res.data["pantograph.F_contact"].min() > 0  # no loss of contact: linear
    return res


@pytest.mark.slow
def test_uniform_string_contact_force_harmonics(fmu_dir, profiled_pantograph):
    """The shipped ASM2 scenario's profile (harmonics 1-3, 7, 8, 14, 15 of the span) on the
    uniform_string preset (mesh 0.25 m), 300 km/h, iterative coupling at 1 ms, 13 s from the
    reflection-free start, evaluated from 4 s: every harmonic above 2 % of the largest within
    2 % in amplitude and 0.02 rad in phase, sigma within 2 %. Measured: amplitude <= 0.75 %,
    phase <= 0.016 rad (n = 14, 15: the mesh; ~0.037 rad with 0.5 m elements), sigma -0.47 %.

    Before the start was chosen free of the anchors' reflections (x0 = 130 m, 20 s) the
    harmonics n = 2, 3 (2.3 N, 1.9 N) were off by up to 90 % and 12 %: waves radiated
    backwards at the dominant 7th and 8th harmonics come back from the first anchor to the
    pantograph at 0.27 times their frequency (Doppler), next to the 2nd harmonic."""
    t_wall = time.perf_counter()
    res = _run_profiled(fmu_dir, profiled_pantograph, Z0_HARMONICS, 300.0)
    n, amp, ph, sig, sig_ref = _harmonic_errors(res, cm.parse_harmonics(Z0_HARMONICS), 300.0, 4.0)
    print(f"\n[1b] uniform string + z0 at the pantograph, 300 km/h: sigma {sig:.3f} N vs {sig_ref:.3f} N "
          f"({100 * (sig / sig_ref - 1):+.2f} %); harmonics {[int(k) for k in n]}: amplitude errors "
          f"{np.round(100 * amp, 2).tolist()} %, phase errors {np.round(ph, 4).tolist()} rad; "
          f"wall {time.perf_counter() - t_wall:.1f} s")
    assert amp.max() < 0.02 and ph.max() < 0.02
    assert abs(sig / sig_ref - 1) < 0.02


@pytest.mark.slow
@pytest.mark.parametrize("vk", [250.0, 350.0])
def test_uniform_string_contact_force_harmonics_other_speeds(fmu_dir, profiled_pantograph, vk):
    """As the 300 km/h check at 250 and 350 km/h (F_mean by Eq. 41). Not at 200 km/h: there
    the first span harmonic lies 0.015 Hz from the moving-frame resonance, whose start-up ring
    needs ~120 s to die out (tests/test_orchestrator.py), far longer than the line's
    reflection-free 13 s. Measured: 250 km/h sigma -0.23 %, amplitude <= 0.27 %, phase
    <= 0.011 rad; 350 km/h sigma -1.05 %, amplitude <= 1.08 %, phase <= 0.003 rad."""
    res = _run_profiled(fmu_dir, profiled_pantograph, Z0_HARMONICS, vk)
    n, amp, ph, sig, sig_ref = _harmonic_errors(res, cm.parse_harmonics(Z0_HARMONICS), vk, 4.0)
    print(f"\n[1b] {vk:g} km/h: sigma {100 * (sig / sig_ref - 1):+.2f} %, amplitude <= {100 * amp.max():.2f} %, "
          f"phase <= {ph.max():.4f} rad")
    assert amp.max() < 0.02 and ph.max() < 0.02
    assert abs(sig / sig_ref - 1) < 0.02


# --- 1c. the same through the FE model's own height profile (pre-sag of the uniform string) ------------

PRESAG = 0.02  # m, tests/data/uniform_string_presag.toml
PRESAG_DESIGN = DATA / "uniform_string_presag.toml"


def presag_harmonics(p: float, n_max: int = 60) -> dict:
    """z0 = h - 4 p s (1 - s), s the position in the span / span: h - 2p/3 + sum 4p/(pi n)^2 cos(2 pi n s)."""
    return {n: 4 * p / (math.pi * n) ** 2 for n in range(1, n_max + 1)}


def _check_presag_profile(model):
    """The FE model's initial contact-wire height is the design's pre-sagged parabola (in an
    interior span): the design height at the supports, h - presag at mid-span, the parabola
    in between to 0.5 % of the pre-sag (the slope is discontinuous at the supports, which one
    slope per node can only approach), and its span harmonics n <= 15 within 1 % of Z_1."""
    d = model.design
    L, h, p = d.span_length, d.contact_wire_height, d.presag
    a = model.config.support_x[model.config.span_index]
    z_ends = model.config.contact_height(np.array([a, a + L / 2, a + L]))
    assert np.allclose(z_ends, [h, h - p, h], atol=1e-6), \
        f"the uniform string's initial height at a support, mid-span, the next support: {z_ends} m"
    s = np.linspace(0.0, 1.0, 521)
    dev = np.max(np.abs(model.config.contact_height(a + L * s) - (h - 4 * p * s * (1 - s))))
    assert dev < 5e-3 * p, f"the initial height is {dev * 1e3:.3f} mm off the pre-sag parabola"
    n, _, Z = model.config.z0_profile(samples=1040).harmonics(15)
    ref = np.array([presag_harmonics(p)[k] for k in n])
    assert np.max(np.abs(Z - ref)) < 0.01 * ref[0]


def test_uniform_string_presag_is_its_initial_height():
    _check_presag_profile(assemble(load_design(PRESAG_DESIGN), mesh_size=0.25))


@pytest.mark.slow
def test_uniform_string_presag_contact_force_harmonics(fmu_dir):
    """The uniform string with a 20 mm pre-sag and the Pantograph3Mass FMU, 300 km/h: the
    closed form's harmonics (Z_n = 4 p / (pi n)^2) within 2 % / 0.02 rad, sigma within 2 %.
    The same profile added at the pantograph's input (as in 1b) measured: amplitude <= 0.9 %,
    phase <= 0.0144 rad, sigma -0.18 % (evaluated from 4 s)."""
    _check_presag_profile(assemble(load_design(PRESAG_DESIGN), mesh_size=0.25))
    x0, t_free = reflection_free_start(V300)
    sc = fe_scenario(PRESAG_DESIGN, x_start=x0, stop=float(math.floor(t_free)), mesh=0.25)
    res = run_scenario(sc, build_dir=fmu_dir, progress=False)
    assert res.outcome.status == "completed", res.outcome.message
    assert res.data["pantograph.F_contact"].min() > 0
    n, amp, ph, sig, sig_ref = _harmonic_errors(res, presag_harmonics(PRESAG), 300.0, 4.0)
    print(f"\n[1c] uniform string with its own pre-sag, 300 km/h: sigma {sig:.3f} N vs {sig_ref:.3f} N "
          f"({100 * (sig / sig_ref - 1):+.2f} %); amplitude <= {100 * amp.max():.2f} %, phase <= {ph.max():.4f} rad")
    assert amp.max() < 0.02 and ph.max() < 0.02
    assert abs(sig / sig_ref - 1) < 0.02


# --- 2. mesh convergence of sigma on the seed line ------------------------------------------------------

SEED8 = DATA / "seed_8spans.toml"


@pytest.mark.slow
def test_seed_sigma_converges_with_the_mesh(fmu_dir):
    """seed.toml on 8 spans (520 m), one Pantograph3Mass at 300 km/h from x = 20 m, iterative
    coupling at 1 ms, elements of 1, 0.5 and 0.25 m; sigma of the 20 Hz low-passed contact
    force over x in [130, 390] m (the first and last two spans excluded).

    Measured with the stitch wires as 2-node string elements (since 6ed1505): sigma = 26.716,
    26.051, 25.996 N; differences 0.665, 0.056 N (ratio 12, observed rate log2 = 3.58); the
    0.25-vs-0.5 m difference is 0.21 % of sigma. With them as released-slope Hermite
    elements (0c33eaf, or 6ed1505 with linear=False for them): 26.056, 25.989, 25.982 N,
    differences 0.067, 0.0063 N (rate 3.41), 0.024 % of sigma: the 2-node stitch wires
    carry ten times the mesh error of sigma."""
    v = V300
    x0, xa, xb = 20.0, 2 * 65.0, 6 * 65.0
    window = ((xa - x0) / v, (xb - x0) / v)
    sig, walls = {}, {}
    for h in (1.0, 0.5, 0.25):
        t_wall = time.perf_counter()
        sc = fe_scenario(SEED8, x_start=x0, stop=4.8, mesh=h, window=window)  # ends at x = 420 m
        res = run_scenario(sc, build_dir=fmu_dir, progress=False)
        assert res.outcome.status == "completed", res.outcome.message
        sig[h] = res.statistics["pantograph"]["std"]
        walls[h] = time.perf_counter() - t_wall
    d1, d2 = abs(sig[1.0] - sig[0.5]), abs(sig[0.5] - sig[0.25])
    rate = math.log2(d1 / d2) if d2 > 0 else math.inf
    print("\n[2] seed, 8 spans, 300 km/h, sigma over x in [130, 390] m: "
          + ", ".join(f"h = {h:g} m: {sig[h]:.4f} N ({walls[h]:.1f} s)" for h in sig)
          + f"; |s1 - s0.5| = {d1:.4f} N, |s0.5 - s0.25| = {d2:.4f} N ({100 * d2 / sig[0.25]:.3f} % of sigma), "
          f"rate log2 = {rate:.2f}")
    assert d2 < d1
    assert d2 < 0.01 * sig[0.25]


# --- 1d. three pantographs on the pre-sagged uniform string ----------------------------------------------

def _three_pantographs(design, x_trailing: float, stop: float, spacing: float, mesh: float = 0.25):
    """fe_scenario with three Pantograph3Mass FMUs ``spacing`` apart on ports 1-3."""
    from orchestrator.scenario import Connection, Instance, PantographRole
    sc = fe_scenario(design, x_start=x_trailing, stop=stop, mesh=mesh)
    sc = sc.with_parameters({"catenary.n_pantographs": 3, "catenary.L": spacing})
    pan = sc.instance("pantograph")
    insts = [i for i in sc.instances if i.name != "pantograph"]
    conns, roles = [], []
    for i in range(1, 4):
        insts.append(Instance(f"p{i}", pan.fmu, dict(pan.parameters)))
        conns += [Connection(f"p{i}.F_contact", f"catenary.F_contact_{i}"),
                  Connection(f"catenary.z_wire_{i}", f"p{i}.z_wire")]
        roles.append(PantographRole(f"p{i}", f"p{i}.F_contact", f"catenary.x_{i}", f"catenary.z_wire_{i}",
                                    f"catenary.uplift_{i}"))
    return replace(sc, instances=tuple(insts), connections=tuple(conns), pantographs=tuple(roles), record=())


@pytest.mark.slow
def test_three_pantographs_on_the_uniform_string_are_the_closed_form(fmu_dir):
    """Three Pantograph3Mass FMUs 37 m apart on the uniform string with its 20 mm pre-sag
    (the FE model's own height profile), 300 km/h, iterative coupling at 0.5 ms: the closed
    form with the 3 x 3 receptances (Eqs. 24-30 for three points) within 2 % on every
    harmonic above 2 % of the pantograph's largest (relative to the largest) and on sigma.
    The middle pantograph starts at the reflection-free point; the run stops at 12 s, before
    the anchors' first reflections reach the leading one (13.3 s less the 37 m it is ahead),
    and is evaluated from 4 s.

    The step is half the single-pantograph checks': the waves between the pantographs
    reach 30-35 Hz in the line's frame (Omega + k v), where HHT's period error,
    ~(omega h)^2 / 12, shifts their phase over the 37-74 m they travel. Measured: at 1 ms
    the harmonics above 10 Hz are 0.15-0.25 rad off (largest difference 7.3 %, sigma within
    1.2 %), at 0.5 ms a quarter of that (second order in the step; 0.06 rad, 1.24-1.97 %,
    sigma +0.05 to +0.24 %); halving the mesh instead changes nothing (4.6-7.3 % at 1 ms)."""
    x_mid, _ = reflection_free_start(V300)
    spacing = 37.0
    sc = _three_pantographs(PRESAG_DESIGN, x_mid - spacing, 12.0, spacing).with_run(step=0.0005)
    res = run_scenario(sc, build_dir=fmu_dir, progress=False)
    assert res.outcome.status == "completed", res.outcome.message
    prof = cm.harmonic_profile(65.0, presag_harmonics(PRESAG), mean=0.0, samples=520)
    ref = cm.steady_contact_forces(prof, V300, ASM2, LumpedPantograph(PantographParameters()),
                                   offsets=(2 * spacing, spacing, 0.0))
    sel = res.time >= 4.0
    x = res.data["catenary.x_3"][sel]
    lines, errors = [], []
    for i, role in enumerate(sc.pantographs):
        F = res.data[role.force][sel]
        assert F.min() > 0  # in contact: linear
        got, _ = harmonics_of_record(x, F, 65.0, ref.n)
        r = ref.F[i]
        big = np.abs(r) > 0.02 * np.abs(r).max()
        diff = float(np.abs(got[big] - r[big]).max() / np.abs(r).max())
        sig = float(np.sqrt(0.5 * np.sum(np.abs(got) ** 2)))
        lines.append(f"{role.name}: harmonics {100 * diff:.2f} %, sigma {sig:.3f} vs {ref.sigma[i]:.3f} N "
                     f"({100 * (sig / ref.sigma[i] - 1):+.2f} %)")
        errors.append((diff, sig / ref.sigma[i] - 1))
    print("\n[1d] three pantographs 37 m apart, uniform string with pre-sag, 300 km/h: " + "; ".join(lines))
    for diff, dsig in errors:
        assert diff < 0.02 and abs(dsig) < 0.02
