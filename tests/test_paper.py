"""`pcosim paper`, static part: the seed paper's FE figures (Figs. 7, 8, 10-13, Table 1) from our
FE model against the paper's values and the targets (/work/shared/reference/catenary_seed.md)."""
import json

import numpy as np
import pytest

import catenary_model as cm
from orchestrator import paper
from orchestrator.cli import main

FIGURES = ["fig7_stiffness.png", "fig8_static_deflection.png", "fig10_wavelength_10Hz.png",
           "fig11_wavelength_vs_frequency.png", "fig12_height.png", "fig13_height_spectrum.png"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    """One run of the command at the default mesh (about 20 s); a result of another part is
    already in paper.json, and must be kept."""
    out = tmp_path_factory.mktemp("paper")
    (out / "paper.json").write_text(json.dumps({"dynamic": {"marker": 1}}))
    code = main(["paper", "--out", str(out), "--no-progress"])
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
    from catenary_model.design import load_design
    from catenary_model.fe_model import assemble, vertical_stiffness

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
    with pytest.raises(cm.ParameterError, match="among"):
        paper.write_paper(tmp_path, parts=("dynamics",))
    with pytest.raises(cm.ParameterError, match=r"mesh_size must be in \(0, 5\] m \(got 0\)"):
        paper.paper_static(tmp_path, mesh_size=0.0)


@pytest.mark.parametrize("value,message", [
    ("0", "--mesh-size must be in (0, 5] m (got 0)"),
    ("-1", "--mesh-size must be in (0, 5] m (got -1)"),
    ("5.5", "--mesh-size must be in (0, 5] m (got 5.5)"),
    ("nan", "--mesh-size must be in (0, 5] m (got nan)"),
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
