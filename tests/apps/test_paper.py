"""`pcosim paper`: the seed paper's FE figures from our FE model against the paper's values and the
targets. Static part (Figs. 7, 8, 10-13, Table 1) by
default; the dynamic part (Figs. 14-16, 18) in its quick mode is a slow test (about 3 min)."""
import json

import numpy as np
import pytest

import catenary_model as cm
from orchestrator.apps import paper
from orchestrator.apps.cli import main

FIGURES = ["fig7_stiffness.png", "fig8_static_deflection.png", "fig10_wavelength_10Hz.png",
           "fig11_wavelength_vs_frequency.png", "fig12_height.png", "fig13_height_spectrum.png"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    """One run of the command's static part at the default mesh (about 15 s); a result of
    another part is already in paper.json, and must be kept."""
    out = tmp_path_factory.mktemp("paper")
    (out / "paper.json").write_text(json.dumps({"dynamic": {"marker": 1}}))
    code = main(["paper", "--out", str(out), "--parts", "static", "--no-progress"])
    return code, out, json.loads((out / "paper.json").read_text())


def test_command_writes_every_figure_and_paper_json(paper_run):
    code, out, doc = paper_run
    assert code == 0
    s = doc["static"]
    assert s["figures"] == FIGURES
    for f in FIGURES:
        assert (out / f).stat().st_size > 10_000
    assert doc["dynamic"] == {"marker": 1}  # other parts' results are kept
    prof = cm.read_profile(out / s["files"][0])  # the closed form / CatenaryASM2 can read it
    assert prof.span_length == pytest.approx(65.0)
    assert prof.z.min() == pytest.approx(s["fig12"]["z0_min_m"], abs=2e-5)


def test_stiffness_meets_the_targets(paper_run):
    """Fig. 7: mean k_z within 2 % of 2538.7 N/m, the profile inside 2200-2800 N/m; Eq. 32."""
    f7 = paper_run[2]["static"]["fig7"]
    assert f7["kz_mean_N_per_m"] == pytest.approx(2538.7, rel=0.02)
    assert 2200.0 <= f7["kz_min_N_per_m"] < f7["kz_max_N_per_m"] <= 2800.0
    assert f7["k_N_per_m2"] == pytest.approx(f7["kz_mean_N_per_m"] ** 2 / (4 * 31_500.0))
    assert f7["asm2_kz_ours_N_per_m"] == pytest.approx(f7["kz_mean_N_per_m"])
    assert f7["pass_kz_mean"] and f7["pass_kz_band"]


def test_wavelength_and_fitted_density_meet_the_targets(paper_run):
    """Fig. 10: lambda(10 Hz) within 3 % of 14.52 m; Table 1: mu(10-40 Hz) within 3 % of
    1.4735 kg/m; Sec. 3.3: v_c = sqrt(T/mu) about 146 m/s."""
    s = paper_run[2]["static"]
    assert s["fig10"]["wavelength_fe_m"] == pytest.approx(14.52, rel=0.03)
    t1 = s["table1"]
    assert t1["10-40"]["mu_kg_per_m"] == pytest.approx(1.4735, rel=0.03)
    assert t1["10-40"]["n_frequencies"] == 31 and t1["pass"]
    for name in ("5-20", "10-20"):  # reported (no target)
        assert 1.0 < t1[name]["mu_kg_per_m"] < 2.0
    f11 = s["fig11"]
    assert f11["frequency_hz"][f11["frequency_hz"].index(10.0)] == 10.0
    assert f11["wavelength_fe_m"][f11["frequency_hz"].index(10.0)] == s["fig10"]["wavelength_fe_m"]
    vc = s["critical_speed"]["asm1_vc_m_per_s"]
    assert vc == pytest.approx(np.sqrt(31_500.0 / t1["10-40"]["mu_kg_per_m"]))
    assert vc == pytest.approx(146.0, rel=0.03)


def test_height_and_spectrum_meet_the_targets(paper_run):
    """Fig. 12: z0 inside 5.292-5.302 m, droppers in tension; Fig. 13: 7th and 8th largest."""
    s = paper_run[2]["static"]
    f12, f13 = s["fig12"], s["fig13"]
    assert 5.292 <= f12["z0_min_m"] < f12["z0_max_m"] <= 5.302
    assert len(f12["dropper_length_m"]) == 7 and min(f12["dropper_tension_N"]) > 0
    assert f12["pass_droppers_in_tension"]
    assert sorted(f13["largest"]) == [7, 8] and f13["harmonic"] == list(range(1, 21))
    assert s["pass"]


def test_fig8_deflection_agrees_with_the_point_stiffness(paper_run):
    """Fig. 8: the FE deflection under the load is F / k_z, k_z from vertical_stiffness (an
    independent solve); ASM2's under-load value is F / (2 sqrt(k T)) (Eq. 31)."""
    from catenary_model.fe import assemble, load_design, vertical_stiffness

    f8 = paper_run[2]["static"]["fig8"]
    model = assemble(load_design("seed"), paper_run[2]["static"]["settings"]["mesh_size_m"])
    for name in ("mid_span", "steady_arm"):
        kz = vertical_stiffness(model, [f8[name]["x_load_m"]])[0]
        assert f8[name]["w0_fe_m"] == pytest.approx(f8["force_N"] / kz, rel=1e-8)
    k = f8["asm2_k_N_per_m2"]
    assert f8["asm2_w0_m"] == pytest.approx(f8["force_N"] / (2 * np.sqrt(k * 31_500.0)))
    assert f8["mid_span"]["x_load_m"] == pytest.approx(975.0 + 32.5)


def test_string_deflection_solves_the_static_string_equation():
    """-T w'' + k w = 0 away from the load, the slope jump is -F/T, w(x0) = F / k_z (Eq. 31)."""
    T, k, F, x0 = 31_500.0, 51.15, 100.0, 3.0
    h = 1e-2
    x = np.array([-40.0, -5.0, 10.0, 60.0])
    w = lambda x: paper.string_deflection(x, x0, F, k, T)
    d2 = (w(x + h) - 2 * w(x) + w(x - h)) / h**2
    assert T * d2 == pytest.approx(k * w(x), rel=1e-4)
    jump = (w(x0 + h) - w(x0)) / h - (w(x0) - w(x0 - h)) / h
    assert jump == pytest.approx(-F / T, rel=1e-2)
    assert w(x0) == pytest.approx(F / cm.vertical_stiffness(cm.SEED_ASM2))


def test_height_spectrum_of_a_known_profile():
    prof = cm.harmonic_profile(65.0, {7: 3e-3, 8: 2e-3j, 2: 0.5e-3}, mean=5.3, samples=1040)
    n, amp = paper.height_spectrum(prof, 20)
    assert amp[6] == pytest.approx(3e-3) and amp[7] == pytest.approx(2e-3)
    assert paper.largest_harmonics(n, amp) == [7, 8]


def test_parts_hook_and_unknown_part(tmp_path):
    assert paper.PARTS["static"] is paper.paper_static
    assert paper.PARTS["dynamic"] is paper.paper_dynamic
    assert list(paper.PARTS) == ["static", "dynamic"]  # the order they run in
    with pytest.raises(cm.ParameterError, match="among"):
        paper.write_paper(tmp_path, parts=("dynamics",))
    for jobs in (0, -1, 1.5, True, 65):
        with pytest.raises(cm.ParameterError, match=r"jobs must be an integer in \[1, 64\]"):
            paper.write_paper(tmp_path / "j", parts=("dynamic",), jobs=jobs)
        with pytest.raises(cm.ParameterError, match="jobs must be"):
            paper.paper_dynamic(tmp_path / "j", jobs=jobs)
    assert not (tmp_path / "j").exists()
    with pytest.raises(cm.ParameterError, match=r"mesh_size must be in \[0.01, 5\] m \(got 0\)"):
        paper.paper_static(tmp_path, mesh_size=0.0)


@pytest.mark.parametrize("value,message", [
    ("0", "--mesh-size must be in [0.01, 5] m (got 0)"),
    ("-1", "--mesh-size must be in [0.01, 5] m (got -1)"),
    ("5.5", "--mesh-size must be in [0.01, 5] m (got 5.5)"),
    ("nan", "--mesh-size must be in [0.01, 5] m (got nan)"),
])
def test_bad_mesh_size_one_line_exit_2(tmp_path, capsys, value, message):
    code, out, err = run(capsys, "paper", "--out", str(tmp_path / "o"), "--mesh-size", value)
    assert code == 2
    assert message in err and err.startswith("pcosim: error: ")
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "o").exists()  # nothing written on bad input


def test_out_is_an_existing_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    code, _, err = run(capsys, "paper", "--out", str(f))
    assert code == 2 and "not a folder" in err and err.count("\n") == 1


# --------------------------------------------------------------------------- the dynamic part

def test_command_defaults():
    from orchestrator.apps.cli import build_parser

    a = build_parser().parse_args(["paper", "--out", "x"])
    assert (a.parts, a.jobs, a.quick, a.mesh_size) == ("static,dynamic", 2, False, 0.5)


@pytest.mark.parametrize("argv,message", [
    (["--parts", "static,dynamics"], "--parts must be a comma-separated list of static, dynamic (got 'static,dynamics')"),
    (["--parts", ""], "--parts must be a comma-separated list of static, dynamic (got '')"),
    (["--parts", "static,static"], "--parts must be a comma-separated list"),
    (["--jobs", "0"], "--jobs must be in [1, 64] (got 0)"),
    (["--jobs", "-3"], "--jobs must be in [1, 64] (got -3)"),
    (["--dask-local", "0"], "--dask-local must be an integer >= 1 (got 0)"),
    (["--dask-local", "2", "--scheduler", "tcp://h:1"], "--dask-local 2 and --scheduler 'tcp://h:1': give one of them"),
])
def test_bad_parts_or_jobs_one_line_exit_2(tmp_path, capsys, argv, message):
    code, out, err = run(capsys, "paper", "--out", str(tmp_path / "o"), *argv)
    assert code == 2
    assert message in err and err.startswith("pcosim: error: ")
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_jobs_not_an_integer_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["paper", "--out", str(tmp_path / "o"), "--jobs", "two"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "invalid int value: 'two'" in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_mean_force_is_eq41():
    """The paper's runs take F_m from Eq. 41; the FMUs' default uplift is its value at 300 km/h."""
    from pantograph_model import SEED_UPLIFT

    assert cm.max_mean_contact_force(300.0) == pytest.approx(157.3)
    assert cm.max_mean_contact_force(np.array([200.0, 350.0])) == pytest.approx([108.8, 188.825])
    assert SEED_UPLIFT == pytest.approx(float(cm.max_mean_contact_force(300.0)), rel=1e-12)


def test_harmonics_of_record_recovers_the_closed_form_with_its_phase_reference():
    """The FE records are compared with ASM2 the way Figs. 14-15 do it: the closed form's
    harmonics refer to x = v t from a support, the record's positions are absolute (supports at
    multiples of 65 m). Sampled over the evaluation window, the closed form's own history
    (Eq. 28) plus a start-up ring at a frequency that is no span harmonic gives back its
    harmonics, and a record shifted by 1 m does not."""
    from pantograph_model import LumpedPantograph, PantographParameters

    prof = cm.harmonic_profile(65.0, {2: 1e-3, 7: 3e-3 * np.exp(0.7j), 8: 2e-3j}, mean=5.3, samples=1040)
    v = 250 / 3.6
    sr = cm.steady_contact_forces(prof, v, cm.SEED_ASM2, LumpedPantograph(PantographParameters()),
                                  mean_force=135.0)
    a, b = paper.DYNAMIC["window_m"]
    x = np.arange(a, b, v * 1e-3)
    ring = 5.0 * np.exp(-(x - a) / 400.0) * np.cos(2 * np.pi * 0.8 * (x - a) / v)
    F = sr.time_history((x % 65.0) / v)[0] + ring
    got, mean = paper.harmonics_of_record(x, F, 65.0, sr.n)
    assert np.abs(sr.F[0]).max() > 5.0  # a real response
    assert np.abs(got - sr.F[0]).max() < 0.01 * np.abs(sr.F[0]).max()
    assert mean == pytest.approx(135.0, abs=0.05)
    shifted, _ = paper.harmonics_of_record(x + 1.0, F, 65.0, sr.n)
    assert np.abs(shifted - sr.F[0]).max() > 0.2 * np.abs(sr.F[0]).max()


def test_the_cosimulation_study_holds_the_papers_settings():
    """The co-simulations of Figs. 14-16 as the study runner's cases: the settings each case's
    scenario gets, computed here from the paper's line positions and Eq. 41 as they are in
    the text (x from 130 m to 1820 m, window 455-1625 m, 1 ms, 20 Hz, 4th-order Butterworth),
    at the shares of F_m asked for (100 % by default)."""
    from orchestrator.apps.paper.runs import cosim_study

    study, data = cosim_study((200, 240, 350, 350), 0.5, levels=(1.0, 1.0, 1.0, 0.7))
    cases = study.cases()
    assert [round(c.values["catenary.speed"] * 3.6, 9) for c in cases] == [200, 240, 350, 350]
    for c, v_kmh, share in zip(cases, (200, 240, 350, 350), (1.0, 1.0, 1.0, 0.7)):
        v = v_kmh / 3.6
        sc, p = c.scenario, {i.name: i.parameters for i in c.scenario.instances}
        assert p["catenary"]["speed"] == v
        assert p["catenary"]["F_mean"] == pytest.approx(share * (0.00097 * v_kmh ** 2 + 70), rel=1e-14)
        assert p["pantograph"]["F_static"] == p["catenary"]["F_mean"]
        assert (p["catenary"]["x_start"], p["catenary"]["mesh_size"]) == (130.0, 0.5)
        n = round(1690.0 / v / 1e-3)
        assert sc.run.step == 1e-3 and sc.run.stop_time == pytest.approx(n * 1e-3, abs=1e-9)
        assert sc.evaluation.start == (455.0 - 130.0) / v and sc.evaluation.end == (1625.0 - 130.0) / v
        assert sc.evaluation.lowpass_hz == 20.0
        assert (sc.evaluation.filter, sc.evaluation.filter_order) == ("butterworth", 4)
    assert data["combine"] == "zip" and data["derived"]["pantograph.F_static"] == "catenary.F_mean"
    default, _ = cosim_study((300,), 0.5)
    assert default.cases()[0].values["catenary.F_mean"] == pytest.approx(157.3, rel=1e-14)


def test_cosimulation_cases_and_the_quick_set():
    """Fig. 16 runs the FE at 70-100 % of F_m at every speed; --quick at 100 % and 70 % at 350
    km/h only."""
    from orchestrator.apps.paper.dynamic import cosim_cases

    D = paper.DYNAMIC
    full = cosim_cases(D["speeds_kmh"], D["force_levels"])
    assert len(full) == 64 and full[:4] == [(200.0, 0.7), (200.0, 0.8), (200.0, 0.9), (200.0, 1.0)]
    quick = cosim_cases(D["quick_speeds_kmh"], D["quick_force_levels"], D["quick_force_level_speeds_kmh"])
    assert quick == [(200.0, 1.0), (300.0, 1.0), (350.0, 0.7), (350.0, 1.0)]


def test_asm2_butterworth_sigma_is_the_summaries_filter_on_its_history():
    """ASM2's sigma after the summaries' Butterworth (its harmonics up to 80 Hz weighted by the
    filter's gain) is what the summaries' statistics give on the closed form's own history
    (6 spans at 300 km/h, sampled at 1 ms, a span every 780 samples), and its ideal sigma is
    Eq. 45; the Butterworth's history is its filtered history."""
    from pantograph_model import LumpedPantograph, PantographParameters

    from orchestrator.apps.paper.dynamic import _asm2_wide, asm2_butterworth, asm2_sigma_butterworth
    from orchestrator.stats import en50317_statistics, lowpass

    prof = cm.harmonic_profile(65.0, {2: 1e-3, 7: 3e-3, 8: 2e-3j, 15: 1e-3, 18: 1e-3, 25: 0.5e-3}, mean=5.3,
                               samples=1040)
    Hp = LumpedPantograph(PantographParameters())
    wide = _asm2_wide(prof, 300.0, cm.SEED_ASM2, Hp)
    assert wide.omega.max() / (2 * np.pi) > 75.0 and wide.mean_force == pytest.approx(157.3)
    dt = 1e-3
    t = dt * np.arange(12 * 780)
    F = wide.time_history(t)[0]
    st = en50317_statistics(t, F, 3 * 780 * dt, 9 * 780 * dt - dt / 2, 20.0)
    assert st["samples"] == 6 * 780
    s_bw = asm2_sigma_butterworth(prof, [300.0], cm.SEED_ASM2, Hp)[0]
    s_id = cm.sigma_vs_speed(prof, [300 / 3.6], cm.SEED_ASM2, Hp)[0, 0]
    assert s_bw < s_id
    assert st["std_butterworth"] == pytest.approx(s_bw, rel=1e-3)
    assert st["std_ideal"] == pytest.approx(s_id, rel=1e-9)
    hist = asm2_butterworth(prof, 300.0, cm.SEED_ASM2, Hp).time_history(t)[0]
    mid = slice(3 * 780, 9 * 780)
    assert np.abs(hist[mid] - lowpass(t, F, 20.0)[mid]).max() < 2e-3 * s_bw


def _fake_run(v, share, sigma_ideal, sigma_bw):
    return {"kind": "cosim", "v_kmh": v, "F_mean_N": share * float(cm.max_mean_contact_force(v)),
            "force_level": share, "status": "completed", "std": sigma_bw, "std_ideal": sigma_ideal,
            "std_butterworth": sigma_bw, "mean": share * float(cm.max_mean_contact_force(v))}


def test_fig16_compares_on_one_definition_at_each_force_level(tmp_path):
    """Fig. 16's numbers from given FE results: the ratios to ASM2 on the ideal band limit and
    on the Butterworth, per share of F_m (None where a share was not run), and its figure."""
    from pantograph_model import LumpedPantograph, PantographParameters

    from orchestrator.apps.paper import dynamic, dynamic_figures
    from orchestrator.apps.paper.reference import jsonable

    prof = cm.harmonic_profile(65.0, {2: 1e-3, 7: 3e-3, 8: 2e-3j}, mean=5.3, samples=1040)
    Hp = LumpedPantograph(PantographParameters())
    speeds = (200, 350)
    cos = {(200.0, 1.0): _fake_run(200, 1.0, 10.0, 9.0), (350.0, 1.0): _fake_run(350, 1.0, 30.0, 27.0),
           (350.0, 0.7): _fake_run(350, 0.7, 29.0, 26.0)}
    f16 = dynamic.fig16(speeds, (0.7, 1.0), cos, prof, cm.SEED_ASM2, cm.SEED_ASM2, Hp)
    ideal = cm.sigma_vs_speed(prof, np.array(speeds) / 3.6, cm.SEED_ASM2, Hp)[0]
    bw = dynamic.asm2_sigma_butterworth(prof, speeds, cm.SEED_ASM2, Hp)
    assert "ideal" in f16["sigma_definition"] and f16["force_levels"] == [0.7, 1.0]
    assert f16["sigma_fe_N"] == [10.0, 30.0] and f16["sigma_fe_butterworth_N"] == [9.0, 27.0]
    assert f16["ratio_fe_to_asm2"] == pytest.approx([10.0 / ideal[0], 30.0 / ideal[1]])
    assert f16["ratio_fe_to_asm2_butterworth"] == pytest.approx([9.0 / bw[0], 27.0 / bw[1]])
    lv = f16["levels"]["70"]
    assert lv["sigma_fe_ideal_N"] == [None, 29.0] and lv["run"] == [False, True]
    assert lv["ratio_fe_to_asm2_ideal"][1] == pytest.approx(29.0 / ideal[1])
    assert lv["F_mean_N"] == pytest.approx(0.7 * cm.max_mean_contact_force(np.array(speeds)))
    assert len(f16["asm2_dense"]["sigma_asm2_butterworth_N"]) == 151
    dynamic_figures.plot_fig16(tmp_path / "fig16.png", jsonable(f16))
    assert (tmp_path / "fig16.png").stat().st_size > 10_000


@pytest.mark.slow
def test_monolithic_runs_on_workers_give_the_in_process_numbers():
    """A monolithic run of Fig. 18 on the study runner's local workers gives the numbers of
    the same run in this process (a short one: L = 1200 m leaves 490 m to go)."""
    from orchestrator.apps.paper.runs import monolithic_case, run_monolithic
    from orchestrator.study import make_executor

    here = monolithic_case(350.0, 1200.0, 1.0)
    with make_executor(jobs=2) as ex:
        there = run_monolithic([(350.0, 1200.0), (300.0, 1200.0)], 1.0, ex, progress=False)
    assert sorted(there) == [(300.0, 1200.0), (350.0, 1200.0)]
    got = there[(350.0, 1200.0)]
    timing = {"wall_s", "model_s", "ms_per_step"}
    assert {k: v for k, v in got.items() if k not in timing} == {k: v for k, v in here.items() if k not in timing}
    assert got["status"] == "completed" and got["steps"] > 4000 and got["sigma_trailing_N"] > 0


DYN_FIGURES = ["fig14_harmonics.png", "fig15_time_history.png", "fig16_sigma_vs_speed.png",
               "fig18_sigma_vs_separation.png"]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """``pcosim paper --parts static,dynamic --quick``: 3 co-simulations (200, 300, 350 km/h)
    and 4 monolithic two-pantograph runs (300, 350 km/h; L = 20, 60 m) on 2 processes, about
    3 min."""
    out = tmp_path_factory.mktemp("paper_quick")
    code = main(["paper", "--out", str(out), "--parts", "static,dynamic", "--quick", "--jobs", "2",
                 "--no-progress"])
    return code, out, json.loads((out / "paper.json").read_text())


@pytest.mark.slow
def test_quick_dynamic_part_writes_its_figures_and_keys(quick_run, capsys):
    code, out, doc = quick_run
    assert code == 0
    d = doc["dynamic"]
    assert d["figures"] == DYN_FIGURES
    for f in DYN_FIGURES:
        assert (out / f).stat().st_size > 10_000
    assert doc["static"]["pass"]
    for key in ("fig14", "fig15", "fig16", "fig18", "fig18_asm2_separation_m", "settings", "timings", "checks"):
        assert key in d
    s = d["settings"]
    assert s["quick"] and s["speeds_kmh"] == [200, 300, 350] and s["detail_speeds_kmh"] == [200, 300, 350]
    assert s["separations_m"] == [20.0, 60.0] and s["separation_speeds_kmh"] == [300, 350]
    assert sorted(d["fig14"]) == sorted(d["fig15"]) == ["200", "300", "350"]
    assert sorted(d["fig18"]) == ["300", "350"]
    # ASM2 uses the static part's k and mu of the same run
    st = doc["static"]
    assert s["asm2_ours"]["k_N_per_m2"] == st["fig7"]["k_N_per_m2"]
    assert s["asm2_ours"]["mu_kg_per_m"] == st["table1"]["10-40"]["mu_kg_per_m"]
    assert "static part" in s["asm2_ours"]["source"]
    assert d["pass"]
    # the co-simulations are a study's cases: a second run skips them and gives the same figures
    assert (s["executor"], s["jobs"], s["fe_cases_folder"]) == ("processes", 2, "dynamic_cases")
    table = (out / "dynamic_cases" / "cases.csv").read_text().splitlines()
    assert len(table) == 5 and all(",completed," in r for r in table[1:])  # 350 km/h at 70 % too


@pytest.mark.slow
def test_quick_fe_sigma_against_asm2(quick_run):
    """Fig. 16: every co-simulation completed, its sigma positive and within a factor 2 of
    ASM2's (our k, mu), both on the ideal band limit, the ratios on the Butterworth beside
    them; the evaluation window long enough (sigma moves < 1 % per span left out); the mean
    force F_m of Eq. 41 on both the catenary and the pantograph; at 350 km/h the FE at 70 % of
    F_m too."""
    f16 = quick_run[2]["dynamic"]["fig16"]
    assert "ideal" in f16["sigma_definition"] and f16["force_levels"] == [0.7, 1.0]
    for i, r in enumerate(f16["fe_runs"]):
        assert r["force_level"] == 1.0 and r["filter"]["kind"] == "butterworth"
        assert f16["sigma_fe_N"][i] == r["std_ideal"] and f16["sigma_fe_butterworth_N"][i] == r["std"]
        assert f16["ratio_fe_to_asm2"][i] == pytest.approx(r["std_ideal"] / f16["sigma_asm2_N"][i])
        assert f16["ratio_fe_to_asm2_butterworth"][i] == pytest.approx(r["std"] / f16["sigma_asm2_butterworth_N"][i])
        assert 0.8 < f16["sigma_asm2_butterworth_N"][i] / f16["sigma_asm2_N"][i] < 1.0
    low = f16["levels"]["70"]
    assert low["run"] == [False, False, True] and low["sigma_fe_ideal_N"][:2] == [None, None]
    assert low["F_mean_N"][2] == pytest.approx(0.7 * (0.00097 * 350**2 + 70))
    assert low["ratio_fe_to_asm2_ideal"][2] == pytest.approx(low["sigma_fe_ideal_N"][2] / f16["sigma_asm2_N"][2])
    for v, s_fe, s_a, Fm, r in zip(f16["speed_kmh"], f16["sigma_fe_N"], f16["sigma_asm2_N"],
                                   f16["F_mean_N"], f16["fe_runs"]):
        assert r["status"] == "completed", r
        assert Fm == pytest.approx(0.00097 * v**2 + 70)
        assert r["F_mean_N"] == pytest.approx(Fm)
        assert s_fe > 0 and 0.5 < s_fe / s_a < 2.0, (v, s_fe, s_a)
        assert r["window_check"]["under_1_pct"]
        assert r["simulated_s"] == pytest.approx((1820 - 130) / (v / 3.6), abs=1e-3)
        assert r["mean"] == pytest.approx(Fm, rel=0.03)
    assert len(f16["asm2_dense"]["speed_kmh"]) == 151


@pytest.mark.slow
def test_quick_harmonics_and_history(quick_run):
    """Figs. 14-15: the FE harmonics give back the band-limited sigma of the record (and the
    Butterworth's, which attenuates the top harmonics a little); the band-limited history over
    the last span has the mean F_m within 2 %; the ASM2 histories have the closed form's sigma,
    ideal and after the Butterworth."""
    d = quick_run[2]["dynamic"]
    for v in ("200", "300", "350"):
        h, g = d["fig14"][v], d["fig15"][v]
        assert h["sigma_fe_from_harmonics_N"] == pytest.approx(h["sigma_fe_time_domain_N"], rel=0.1)
        assert h["sigma_fe_from_harmonics_N"] == pytest.approx(h["sigma_fe_ideal_N"], rel=0.05)
        assert h["sigma_fe_time_domain_N"] == h["sigma_fe_butterworth_N"]
        assert len(h["n"]) == len(h["amplitude_fe_N"]) == len(h["amplitude_asm2_N"])
        assert max(h["frequency_hz"]) < 20.0
        assert g["span_start_m"] == 1560.0
        assert min(g["x_from_support_m"]) >= 0 and max(g["x_from_support_m"]) < 65.0
        assert abs(g["mean_fe_rel_to_F_mean"]) < 0.02
        assert np.mean(g["F_fe_N"]) == pytest.approx(g["F_mean_N"], rel=0.02)
        F_a = np.array(g["F_asm2_N"][:-1])  # one period without the repeated end point
        assert F_a.std() == pytest.approx(h["sigma_asm2_N"], rel=0.01)
        assert np.std(g["F_asm2_butterworth_N"][:-1]) == pytest.approx(h["sigma_asm2_butterworth_N"], rel=0.01)
        assert len(g["F_fe_butterworth_N"]) == len(g["F_fe_N"])


@pytest.mark.slow
def test_quick_separation_runs(quick_run):
    """Fig. 18 (monolithic solver): the trailing pantograph's sigma positive and within a
    factor 3 of ASM2's, its mean force F_m; at L = 60 m the leading one's sigma is within 15 %
    of the single co-simulation at the same speed (a cross-check of the two FE solvers; at
    L = 20 m the trailing pantograph disturbs the leading one strongly, in ASM2 too: measured
    FE 34.6 vs 25.3 N single at 300 km/h, ASM2 38.3 vs 24.3 N)."""
    d = quick_run[2]["dynamic"]
    single = dict(zip(d["fig16"]["speed_kmh"], d["fig16"]["sigma_fe_N"]))
    for v, g in d["fig18"].items():
        assert len(g["sigma_asm2_dense_N"]) == len(d["fig18_asm2_separation_m"]) == 391
        assert g["separation_m"] == [20.0, 60.0]
        for s2, a2, r in zip(g["sigma_fe_trailing_N"], g["sigma_asm2_N"], g["runs"]):
            assert r["status"] == "completed"
            assert s2 > 0 and 1 / 3 < s2 / a2 < 3.0
            assert r["mean_trailing_N"] == pytest.approx(g["F_mean_N"], rel=0.03)
        assert g["sigma_fe_leading_N"][1] == pytest.approx(single[int(v)], rel=0.15)
        assert g["sigma_asm2_leading_N"][0] > 1.3 * g["sigma_asm2_single_N"]  # L = 20 m


@pytest.mark.slow
def test_quick_dynamic_part_again_on_a_dask_cluster(quick_run, capsys):
    """The dynamic part run again into the same folder, on a Dask LocalCluster: the
    co-simulations done are skipped (their study folder resumes), the monolithic runs go to
    the Dask workers, and every FE number is the same as on the local processes."""
    code, out, doc = quick_run
    before = doc["dynamic"]
    again = main(["paper", "--out", str(out), "--parts", "dynamic", "--quick", "--dask-local", "2", "--no-progress"])
    assert again == 0
    after = json.loads((out / "paper.json").read_text())["dynamic"]
    assert (after["settings"]["executor"], after["settings"]["jobs"]) == ("dask", 2)
    study = json.loads((out / "dynamic_cases" / "study.json").read_text())
    assert (study["skipped"], study["ran"]) == (4, 0)
    assert after["fig16"]["sigma_fe_N"] == before["fig16"]["sigma_fe_N"]
    for v in before["fig18"]:
        assert after["fig18"][v]["sigma_fe_trailing_N"] == before["fig18"][v]["sigma_fe_trailing_N"]
        assert after["fig18"][v]["sigma_fe_leading_N"] == before["fig18"][v]["sigma_fe_leading_N"]
    assert after["fig14"]["300"]["amplitude_fe_N"] == before["fig14"]["300"]["amplitude_fe_N"]
