"""The closed-form check of every ASM2 run (``summary["closed_form"]``, ``closed_form.png``,
``pcosim check``): agreement with the closed form, its numbers against an independent
recomputation, a foreign pantograph with ``[pantographs.lumped]``, the reasons it does not
apply, the ring estimate on a record of known content, and the command's exit statuses."""
import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import catenary_model as cm
from orchestrator.apps.cli import main
from tests.helpers import build_foreign_fmus
from orchestrator.apps.closed_form import compare, scenario_profile
from orchestrator.build import resolve_fmus
from orchestrator.evaluation.closed_form import closed_form_model, closed_form_summary, ring_fit
from orchestrator.run import run_scenario
from orchestrator.scenario import ScenarioError, load_scenario, parse_scenario
from orchestrator.stats import en50317_statistics
from pantograph_model import LumpedPantograph, PantographParameters
from tests.helpers import REPO_ROOT
from orchestrator.shipped import SCENARIO_DIR

SINGLE = SCENARIO_DIR / "asm2_single.toml"
FOREIGN = REPO_ROOT / "tests" / "fmus" / "foreign"
#: the foreign pantographs' chain, as their author states it
LUMPED = '''
[pantographs.lumped]
m = [7.2, 15.0]
c = [10.0, 90.0]
k = [4200.0, 50.0]
k_h = 50000.0
'''
THEIRS = PantographParameters(m=(7.2, 15.0), c=(10.0, 90.0), k=(4200.0, 50.0), k_h=50_000.0)


@pytest.fixture(scope="module")
def single(tmp_path_factory, fmu_dir):
    """The shipped single-pantograph scenario as it is, without the companion runs."""
    out = tmp_path_factory.mktemp("single")
    res = run_scenario(load_scenario(SINGLE).with_run(error_estimate=False), out_dir=out, build_dir=fmu_dir,
                       progress=False)
    assert res.outcome.status == "completed"
    return res, out


def test_an_asm2_run_writes_the_block_and_agrees_within_1_pct(single):
    """Harmonics within 0.2 % of the largest, sigma like with like within 0.1 %, both ways;
    the record's sigma against Eq. 45 differs by the window's own effect (10 s are 12.8
    spans), which the closed form over the same window reproduces."""
    res, out = single
    block = json.loads((out / "summary.json").read_text())["closed_form"]
    assert block["applies"] and "closed_form.png" in json.loads((out / "summary.json").read_text())["files"]
    assert (out / "closed_form.png").stat().st_size > 10_000
    p = block["pantographs"]["pantograph"]
    assert p["receptance"] == "the parameters of its Pantograph3Mass FMU" and p["port"] == 1
    assert block["largest_harmonic_difference"]["value"] < 2e-3  # 1.6e-3 at 4 ms
    assert block["largest_sigma_difference"]["value"] < 1e-3  # 3.4e-4 ideal, 6.4e-4 Butterworth
    for kind, s in p["sigma"].items():
        assert abs(s["record_harmonics_vs_closed_form"]) < 1e-3, kind
        assert abs(s["record_vs_closed_form_in_window"]) < 1e-3, kind
        assert abs(s["record_vs_closed_form"] - s["window_effect"]) < 1e-3, kind
    ring = p["ring"]
    assert ring["frequency_hz"] == pytest.approx(0.7705, abs=1e-3)
    assert ring["amplitude_N"] < 0.1  # the FMU starts in the steady deflection: little is excited
    assert ring["harmonics_change_with_ring_fitted"] < 1e-4 and ring["harmonics_change_second_half"] < 1e-4
    assert "0.77 Hz" in block["ring"]["statement"]


def test_the_numbers_equal_an_independent_recomputation(single):
    """Harmonics as the master's tests compute them (``compare``), the record's sigmas as the
    run's statistics, the closed form's as Eq. 45 in ``catenary_model`` and as the sum over
    the Butterworth's gain written out, the closed form in the window from its time history."""
    res, _ = single
    block = res.summary["closed_form"]
    p = block["pantographs"]["pantograph"]
    h = p["harmonics"]
    n, got, ref, _, sig_ref, _ = compare(res)[0]["pantograph"]
    assert h["n"] == n.tolist()
    np.testing.assert_allclose(h["record_N"], np.abs(got), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(h["closed_form_N"], np.abs(ref), rtol=1e-9, atol=1e-12)
    big = np.abs(ref) > 0.01 * np.abs(ref).max()
    np.testing.assert_allclose(np.radians(h["closed_form_phase_deg"])[big], np.angle(ref[big]), atol=1e-9)
    np.testing.assert_allclose(np.radians(h["record_phase_deg"])[big], np.angle(got[big]), atol=1e-9)
    np.testing.assert_allclose(h["difference"], np.abs(got - ref) / np.abs(ref).max(), rtol=1e-6, atol=1e-12)
    stats = res.summary["pantographs"]["pantograph"]
    assert p["sigma"]["ideal"]["record_N"] == pytest.approx(stats["std_ideal"], rel=1e-12)
    assert p["sigma"]["butterworth"]["record_N"] == pytest.approx(stats["std_butterworth"], rel=1e-12)
    assert p["sigma"]["ideal"]["closed_form_N"] == pytest.approx(sig_ref, rel=1e-9)
    assert p["sigma"]["ideal"]["record_harmonics_N"] == pytest.approx(np.sqrt(0.5 * np.sum(np.abs(got) ** 2)), rel=1e-9)
    sc = res.scenario
    wide = cm.steady_contact_forces(scenario_profile(sc), sc.instance("catenary").parameters["speed"], cm.SEED_ASM2,
                                    LumpedPantograph(), f_max_hz=100.0)
    f = wide.omega / (2 * np.pi)
    bw = np.sqrt(0.5 * np.sum(np.abs(wide.F[0]) ** 2 / (1 + (f / 20.0) ** 8) ** 2))
    assert p["sigma"]["butterworth"]["closed_form_N"] == pytest.approx(bw, rel=1e-9)
    hist = wide.time_history(res.time)[0]
    st = en50317_statistics(res.time, hist, 10.0, 20.0)
    assert p["sigma"]["ideal"]["closed_form_in_window_N"] == pytest.approx(st["std_ideal"], rel=1e-6)
    assert p["sigma"]["butterworth"]["closed_form_in_window_N"] == pytest.approx(st["std_butterworth"], rel=1e-6)


def test_the_ring_estimate_finds_a_ring_of_known_amplitude():
    """A record made of span harmonics and a decaying ring 0.02 Hz off the resonance: the ring
    fitted beside the harmonics has the amplitude put in (mid-window, start, end), and the
    harmonics are those put in."""
    v, span, f_r, tau = 250 / 3, 65.0, 0.7705, 40.0
    t = np.arange(10.0, 20.0, 0.004)
    x = v * t
    n = np.arange(1, 16)
    Fn = np.zeros(n.size, complex)
    Fn[[6, 7, 13]] = [40 * np.exp(0.3j), 50 * np.exp(-1j), 20j]
    ring = 5.0 * np.exp(-(t - 15.0) / tau)
    F = 157.0 + (Fn * np.exp(2j * np.pi * np.outer(x, n) / span)).real.sum(1) + ring * np.cos(
        2 * np.pi * (f_r + 0.02) * t + 0.4)
    got, f, (a0, am, a1) = ring_fit(t, x, F, span, n, f_r)
    assert f == pytest.approx(f_r + 0.02, abs=1e-3)
    assert am == pytest.approx(5.0, rel=0.01)
    assert a0 == pytest.approx(5.0 * np.exp(5 / tau), rel=0.05) and a1 == pytest.approx(5.0 * np.exp(-5 / tau), rel=0.05)
    assert np.abs(got - Fn).max() < 1e-3 * np.abs(Fn).max()


@pytest.fixture(scope="module")
def foreign_fmus(tmp_path_factory):
    """The foreign pantograph FMUs, built with `pythonfmu build` alone."""
    return build_foreign_fmus(tmp_path_factory.mktemp("foreign"))


def _foreign_scenario(tmp_path, fmu: Path, lumped: bool = True, transformed: bool = False) -> Path:
    """The shipped scenario with a foreign pantograph, 8 s evaluated from 3 s."""
    text = SINGLE.read_text().replace('fmu = "Pantograph3Mass"', f'fmu = "{fmu}"')
    text = text.replace("stop_time = 20.0", "stop_time = 8.0").replace("start = 10.0", "start = 3.0")
    if transformed:  # its height in mm, its force on the pantograph (up)
        start = text.index("connections = [")
        text = text.replace(text[start:text.index("\n]", start) + 2], '''connections = [
  { source = "pantograph.F_contact", target = "catenary.F_contact_1", factor = -1.0 },
  { source = "catenary.z_wire_1", target = "pantograph.z_wire", factor = 1000.0 },
]''').replace('force = "pantograph.F_contact"', 'force = "catenary.F_contact_1"')
    p = tmp_path / "scenario.toml"
    p.write_text(text + (LUMPED if lumped else ""))
    return p


def _run(scenario: Path, out: Path, fmu_dir: Path, *options) -> dict:
    """`pcosim run` in a process of its own (a plain pythonfmu FMU is instantiated once per process)."""
    done = subprocess.run([sys.executable, "-m", "orchestrator.apps.cli", "run", str(scenario), "--out", str(out),
                           "--build-dir", str(fmu_dir), "--no-progress", "--no-error-estimate", *options],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads((out / "summary.json").read_text())


def test_a_foreign_pantograph_with_its_lumped_table_gets_the_block(foreign_fmus, tmp_path, fmu_dir):
    """A plain pythonfmu pantograph: the block names where its receptance comes from.
    Coupled 'auto' at 1 ms, first order in the step (the pantograph holds its input): the
    harmonics within 4 % (and 1.5 % at 0.4 ms: the slow test below)."""
    scenario = _foreign_scenario(tmp_path, foreign_fmus / "ForeignPantograph.fmu")
    s = _run(scenario, tmp_path / "out", fmu_dir, "--algorithm", "auto", "--step", "0.001")
    block = s["closed_form"]
    assert block["applies"], block
    p = block["pantographs"]["pantograph"]
    assert p["receptance"] == "[pantographs.lumped] of 'pantograph'"
    assert p["lumped"] == {"m": [7.2, 15.0], "c": [10.0, 90.0], "k": [4200.0, 50.0], "k_h": 50000.0}
    assert p["record_force"] == "catenary.F_contact_1 = pantograph.F_contact"
    assert block["largest_harmonic_difference"]["value"] < 0.04  # 2.8 % at 1 ms
    assert block["largest_sigma_difference"]["value"] < 0.03  # 1.6 %
    assert (tmp_path / "out" / "closed_form.png").is_file()


def test_a_transformed_connection_is_compared_as_the_catenary_receives_it(single):
    """The same record, as if the pantograph reported its force positive up and the
    connection carried factor -1: the same block, which says what it compared."""
    res, _ = single
    data = res.scenario.to_dict()
    data["connections"][0] = {"source": "pantograph.F_contact", "target": "catenary.F_contact_1", "factor": -1.0}
    sc = parse_scenario(data)
    flipped = dict(res.data, **{"pantograph.F_contact": -res.data["pantograph.F_contact"]})
    block = closed_form_summary(sc, _files(res), res.time, flipped)
    p, q = block["pantographs"]["pantograph"], res.summary["closed_form"]["pantographs"]["pantograph"]
    assert p["record_force"] == "catenary.F_contact_1 = -1 x pantograph.F_contact"
    np.testing.assert_allclose(p["harmonics"]["record_N"], q["harmonics"]["record_N"], rtol=1e-9, atol=1e-9)
    assert p["sigma"]["ideal"]["record_N"] == pytest.approx(q["sigma"]["ideal"]["record_N"], rel=1e-12)
    assert p["record_mean_N"] == pytest.approx(q["record_mean_N"], rel=1e-12)


def test_an_unknown_receptance_or_catenary_gives_the_reason(foreign_fmus, tmp_path, fmu_dir):
    sc = load_scenario(_foreign_scenario(tmp_path, foreign_fmus / "ForeignPantograph.fmu", lumped=False))
    block = closed_form_summary(sc, resolve_fmus(sc, fmu_dir), np.zeros(0), {})
    assert block == {"applies": False, "reason": (
        "pantograph 'pantograph' (FMU ForeignPantograph) on contact point 1: its receptance is unknown; give its "
        "chain in a [pantographs.lumped] table (m, c, k, k_h) of its [[pantographs]] role")}
    fe = load_scenario(SCENARIO_DIR / "fe_single.toml")
    block = closed_form_summary(fe, resolve_fmus(fe, fmu_dir), np.zeros(0), {})
    assert not block["applies"] and block["reason"].startswith("no instance is the CatenaryASM2 FMU")


def _files(res) -> dict:
    """{instance: the FMU file} a run used."""
    return {name: Path(inst["fmu"]) for name, inst in res.summary["instances"].items()}


def test_a_pcosim_fmu_given_by_its_file_counts(single):
    """The catenary and the pantograph named by their built files, not by name."""
    res, _ = single
    data = res.scenario.to_dict()
    for inst in data["instances"]:
        inst["fmu"] = str(_files(res)[inst["name"]])
    by_file = parse_scenario(data)
    block = closed_form_summary(by_file, resolve_fmus(by_file), res.time, res.data)
    mine, theirs = block["pantographs"]["pantograph"], res.summary["closed_form"]["pantographs"]["pantograph"]
    assert mine["receptance"] == theirs["receptance"] and mine["lumped"] == theirs["lumped"]
    np.testing.assert_allclose(mine["harmonics"]["closed_form_N"], theirs["harmonics"]["closed_form_N"], rtol=1e-12)
    np.testing.assert_allclose(mine["harmonics"]["record_N"], theirs["harmonics"]["record_N"], rtol=1e-9, atol=1e-9)


MULTIPLE = SCENARIO_DIR / "asm2_multiple.toml"


def test_each_contact_point_gets_its_pantograph(fmu_dir):
    """Four pantographs: contact point i, its offset and the role connected to it."""
    sc = load_scenario(MULTIPLE)
    m = closed_form_model(sc, resolve_fmus(sc, fmu_dir))
    assert m.offsets == (600.0, 400.0, 200.0, 0.0) and m.speed == pytest.approx(250 / 3.6)
    assert [(p.index, p.name, p.force) for p in m.ports] == [(i, f"p{i}", f"p{i}.F_contact") for i in range(1, 5)]
    assert all(p.params == PantographParameters(F_static=0.0) for p in m.ports)


def _three(sc):
    """The four-pantograph scenario without its trailing pantograph: 400, 200, 0 m."""
    data = sc.to_dict()
    data["instances"] = [i for i in data["instances"] if i["name"] != "p4"]
    data["connections"] = [c for c in data["connections"] if "p4." not in c["source"] + c["target"]]
    data["pantographs"] = [r for r in data["pantographs"] if r["name"] != "p4"]
    data["instances"][0]["parameters"].update(n_pantographs=3, offsets="400, 200, 0")
    return parse_scenario(data)


@pytest.mark.slow
def test_three_pantographs_agree_within_1_pct(fmu_dir):
    """250 km/h, 400 and 200 m ahead of the trailing one, 40 s evaluated from 20 s."""
    res = run_scenario(_three(load_scenario(MULTIPLE)).with_run(error_estimate=False), build_dir=fmu_dir,
                       progress=False)
    block = res.summary["closed_form"]
    assert list(block["pantographs"]) == ["p1", "p2", "p3"] and block["offsets_m"] == [400.0, 200.0, 0.0]
    assert block["largest_harmonic_difference"]["value"] < 0.01  # 0.26 %
    assert block["largest_sigma_difference"]["value"] < 0.01  # 0.06 %


@pytest.fixture(scope="module")
def short_run(tmp_path_factory, fmu_dir):
    """A run too short for the comparison: 1 s evaluated from 0.5 s."""
    out = tmp_path_factory.mktemp("short")
    sc = load_scenario(SINGLE).with_run(stop_time=1.0, error_estimate=False).with_evaluation(start=0.5)
    run_scenario(sc, out_dir=out, build_dir=fmu_dir, progress=False)
    return out


def test_a_too_short_window_gives_the_reason_and_no_plot(short_run):
    s = json.loads((short_run / "summary.json").read_text())
    assert s["closed_form"] == {"applies": False, "reason": "the evaluation window [0.5, 1] s of the record holds "
                                                            "0.641 passes of the 65 m span: at least 4 are needed"}
    assert "closed_form.png" not in s["files"] and not (short_run / "closed_form.png").exists()


def test_pcosim_check_prints_the_table_and_json(single, capsys):
    _, out = single
    assert main(["check", str(out)]) == 0
    text = capsys.readouterr().out
    for part in ("pantograph 'pantograph': contact point 1", "|F| record", "sigma, ideal band limit",
                 "sigma, Butterworth order 4", "largest difference: 0.1", "ring: the start-up ring"):
        assert part in text, part
    assert len([line for line in text.splitlines() if line.strip().startswith(("7 ", "8 ", "14 "))]) == 3
    assert main(["check", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads((out / "summary.json").read_text())["closed_form"]


def test_pcosim_check_errors_exit_2_in_one_line(tmp_path, short_run, capsys):
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "summary.json").write_text(json.dumps({"status": "completed"}))
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "summary.json").write_text("{")
    for folder, message in ((tmp_path, "holds no summary.json"), (tmp_path / "none", "does not exist"),
                            (tmp_path / "old", "has no closed_form block"), (tmp_path / "bad", "cannot be read as JSON"),
                            (short_run, "the closed form does not apply to the run in")):
        assert main(["check", str(folder)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("pcosim: error: ") and message in err and err.count("\n") == 1, err
    assert "at least 4 are needed" in err


@pytest.mark.parametrize("table,message", [
    ("m = [7.2, -15.0]\nc = [10.0, 90.0]\nk = [4200.0, 50.0]", "parameter 'm[2]' must be > 0 (got -15)"),
    ("m = [7.2]\nc = [10.0, 90.0]\nk = [4200.0]", "parameter 'c' must have one value per mass (1), got 2"),
    ("m = [7.2]\nc = [10.0]\nk = [4200.0]\nF_static = 120.0", "unknown key(s) ['F_static']"),
    ("m = [7.2]\nc = [10.0]", "lacks ['k']"),
    ("m = [7.2]\nc = [10.0]\nk = [1.0]\nk_h = 0.0", "parameter 'k_h' must be > 0 (got 0)"),
])
def test_a_bad_lumped_table_is_refused_in_one_line(tmp_path, table, message):
    p = tmp_path / "s.toml"
    p.write_text(SINGLE.read_text() + "\n[pantographs.lumped]\n" + table + "\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    assert "'s.toml' [pantographs.lumped] of 'pantograph'" in str(exc.value) and message in str(exc.value)
    assert "\n" not in str(exc.value)


def test_the_lumped_table_survives_ssp(tmp_path, fmu_dir):
    from orchestrator.ssp import export_ssp, load_ssp
    sc = load_scenario(_foreign_scenario(tmp_path, "Pantograph2Mass"))
    assert sc.pantographs[0].lumped == {"m": [7.2, 15.0], "c": [10.0, 90.0], "k": [4200.0, 50.0], "k_h": 50000.0}
    back = load_ssp(export_ssp(sc, tmp_path / "s.ssp", paths=resolve_fmus(sc, fmu_dir)))
    assert back.pantographs == sc.pantographs


@pytest.mark.slow
def test_a_foreign_pantograph_at_a_fine_step_agrees_within_1_pct(foreign_fmus, tmp_path, fmu_dir):
    """The plain foreign pantograph, 'auto' at 0.4 ms, 20 s evaluated from 10 s (the shipped
    scenario's window); the closed form is the one the FMU tests compute for it."""
    text = _foreign_scenario(tmp_path, foreign_fmus / "ForeignPantograph.fmu").read_text()
    p = tmp_path / "fine.toml"
    p.write_text(text.replace("stop_time = 8.0", "stop_time = 20.0").replace("start = 3.0", "start = 10.0"))
    block = _run(p, tmp_path / "out", fmu_dir, "--algorithm", "auto", "--step", "0.0004")["closed_form"]
    assert block["largest_harmonic_difference"]["value"] < 0.015  # 1.1 %
    assert block["largest_sigma_difference"]["value"] < 0.01  # 0.63 %
    npz = np.load(tmp_path / "out" / "results.npz")
    res = SimpleNamespace(scenario=load_scenario(p), time=npz["time"], data={k: npz[k] for k in npz.files})
    _, got, ref, *_ = compare(res, THEIRS)[0]["pantograph"]
    np.testing.assert_allclose(block["pantographs"]["pantograph"]["harmonics"]["closed_form_N"], np.abs(ref),
                               rtol=1e-9, atol=1e-12)
