"""sigma of the contact force, both ways: the ideal band limit (the closed form's, Eq. 45)
and the zero-phase Butterworth (EN 50317's measurement practice, the summaries' default),
against Parseval on known harmonics and the filter's gain; the scenario keys that choose
one; what a summary reports."""
import numpy as np
import pytest

import catenary_model as cm

from orchestrator.run import run_scenario
from orchestrator.scenario import ScenarioError, load_scenario, parse_scenario
from orchestrator.stats import en50317_statistics, filter_gain, harmonic_std, lowpass
from orchestrator.study.spec import StudyError, apply
from orchestrator.shipped import SCENARIO_DIR

SINGLE = SCENARIO_DIR / "asm2_single.toml"


def _record(freqs, amps, phases, dt, t_end, mean=150.0):
    t = dt * np.arange(int(round(t_end / dt)) + 1)
    F = mean + sum(a * np.cos(2 * np.pi * f * t + p) for f, a, p in zip(freqs, amps, phases))
    return t, F


def test_filter_gain():
    f = np.array([0.0, 10.0, 20.0, 40.0])
    assert filter_gain(f, 20.0) == pytest.approx([1.0, 1 / (1 + 0.5 ** 8), 0.5, 1 / 257])
    assert filter_gain(f, 20.0, order=2) == pytest.approx([1.0, 1 / (1 + 0.5 ** 4), 0.5, 1 / 17])
    assert list(filter_gain(f, 20.0, "ideal")) == [1.0, 1.0, 0.0, 0.0]  # f < f_c, as Eq. 45 keeps
    assert filter_gain(f.reshape(2, 2), 20.0).shape == (2, 2)
    with pytest.raises(ValueError, match=r"filter kind must be one of \['butterworth', 'ideal'\] \(got 'bessel'\)"):
        filter_gain(f, 20.0, "bessel")
    with pytest.raises(ValueError, match=r"filter order must be an integer >= 1 \(got 0\)"):
        lowpass(f, f, 20.0, order=0)


def test_ideal_sigma_is_parseval_on_the_harmonics():
    """A record periodic in its 4 s window (harmonics of 0.25 Hz; the record goes on beyond
    it): its ideal sigma is sqrt(1/2 sum |F_n|^2) over the harmonics below 20 Hz (one at 20 Hz
    and two above are taken away), the closed form's Eq. 45 on the same harmonics."""
    freqs = np.array([1.25, 7.5, 12.0, 19.75, 20.0, 26.5, 41.0])
    amps = np.array([4.0, 10.0, 6.0, 3.0, 5.0, 8.0, 2.0])
    dt, start = 1e-3, 1.5
    t, F = _record(freqs, amps, np.linspace(0.1, 2.0, freqs.size), dt, 8.0)
    st = en50317_statistics(t, F, start, start + 4.0 - dt / 2, 20.0, kind="ideal")
    assert st["samples"] == 4000
    parseval = np.sqrt(0.5 * np.sum(amps[freqs < 20.0] ** 2))
    assert harmonic_std(amps, freqs, 20.0, "ideal") == pytest.approx(parseval, rel=1e-12)
    assert float(cm.contact_force_std(amps, 2 * np.pi * freqs, 20.0)) == pytest.approx(parseval, rel=1e-12)
    assert st["std"] == st["std_ideal"]
    assert abs(st["std_ideal"] / parseval - 1) < 1e-6
    assert st["mean"] == pytest.approx(150.0, rel=1e-12)
    assert st["filter"] == {"kind": "ideal", "order": None, "cutoff_hz": 20.0, "zero_phase": True}
    # the default statistics give the same ideal sigma beside the Butterworth's
    default = en50317_statistics(t, F, start, start + 4.0 - dt / 2, 20.0)
    assert default["std_ideal"] == st["std_ideal"] and default["std"] == default["std_butterworth"]
    assert default["filter"] == {"kind": "butterworth", "order": 4, "cutoff_hz": 20.0, "zero_phase": True}
    assert st["std_butterworth"] == default["std_butterworth"]  # with the ideal filter: order 4


@pytest.mark.parametrize("f_hz", [10.0, 18.0])
def test_butterworth_sigma_of_a_harmonic_is_its_gain(f_hz):
    """A pure harmonic over 5 s (whole periods) of an 8 s record at 0.5 ms, away from the
    filter's edge transients: the zero-phase Butterworth's sigma is A / sqrt(2) g(f). (The
    digital filter's gain differs from the analogue prototype's by O((f/fs)^2).)"""
    A, dt = 7.0, 5e-4
    t, F = _record([f_hz], [A], [0.4], dt, 8.0)
    st = en50317_statistics(t, F, 1.5, 6.5 - dt / 2, 20.0)
    want = A / np.sqrt(2) * filter_gain(f_hz, 20.0)
    assert abs(st["std"] / want - 1) < 1e-3
    assert st["std_butterworth"] == st["std"]
    assert st["std_ideal"] == pytest.approx(A / np.sqrt(2), rel=1e-9)
    assert harmonic_std([A], [f_hz], 20.0) == pytest.approx(want, rel=1e-12)
    order2 = en50317_statistics(t, F, 1.5, 6.5 - dt / 2, 20.0, order=2)
    assert abs(order2["std"] / (A / np.sqrt(2) * filter_gain(f_hz, 20.0, order=2)) - 1) < 1e-3
    assert order2["filter"]["order"] == 2


def _scenario_text(extra: str) -> dict:
    import tomllib
    text = SINGLE.read_text().replace("lowpass_hz = 20.0", "lowpass_hz = 20.0\n" + extra)
    return tomllib.loads(text)


@pytest.mark.parametrize("extra,message", [
    ('filter = "chebyshev"', "[evaluation] filter must be one of ['butterworth', 'ideal'] (got 'chebyshev')"),
    ("filter = 4", "[evaluation] filter must be one of ['butterworth', 'ideal'] (got 4)"),
    ("filter_order = 0", "[evaluation] filter_order must be an integer in [1, 10] (got 0)"),
    ("filter_order = 11", "[evaluation] filter_order must be an integer in [1, 10] (got 11)"),
    ("filter_order = 4.0", "[evaluation] filter_order must be an integer in [1, 10] (got 4.0)"),
    ("filter_order = true", "[evaluation] filter_order must be an integer in [1, 10] (got True)"),
    ('filter_order = "4"', "[evaluation] filter_order must be an integer in [1, 10] (got '4')"),
])
def test_bad_filter_keys_are_one_line_errors(extra, message):
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(_scenario_text(extra))
    assert str(exc.value) == message


def test_filter_keys_in_toml_with_evaluation_and_studies():
    sc = parse_scenario(_scenario_text('filter = "ideal"\nfilter_order = 6'))
    assert (sc.evaluation.filter, sc.evaluation.filter_order) == ("ideal", 6)
    base = load_scenario(SINGLE)
    assert (base.evaluation.filter, base.evaluation.filter_order) == ("butterworth", 4)
    assert base.with_evaluation(filter_order=10).evaluation.filter_order == 10
    with pytest.raises(ScenarioError, match=r"filter_order must be an integer in \[1, 10\] \(got 12\)"):
        base.with_evaluation(filter_order=12)
    assert apply(base, {"evaluation.filter": "ideal"}).evaluation.filter == "ideal"
    with pytest.raises(StudyError, match=r"\[evaluation\] filter must be one of"):
        apply(base, {"evaluation.filter": "fir"})
    assert parse_scenario(base.to_dict()).evaluation == base.evaluation


@pytest.mark.parametrize("kind,order", [("butterworth", 4), ("ideal", 6)])
def test_the_summary_reports_sigma_both_ways(fmu_dir, kind, order):
    """A short ASM2 run (3 s at 4 ms): the summary's std is the chosen filter's, beside
    std_butterworth and std_ideal, which are those of the statistics of its own record; the
    filter is described per pantograph and in the settings."""
    sc = load_scenario(SINGLE).with_run(stop_time=3.0).with_evaluation(start=1.0, filter=kind, filter_order=order)
    res = run_scenario(sc, build_dir=fmu_dir, progress=False, write_plots=False)
    assert res.summary["status"] == "completed"
    st = res.summary["pantographs"]["pantograph"]
    desc = {"kind": kind, "order": None if kind == "ideal" else order, "cutoff_hz": 20.0, "zero_phase": True}
    assert st["filter"] == res.summary["settings"]["filter"] == desc
    assert res.summary["settings"]["lowpass_hz"] == st["lowpass_hz"] == 20.0
    assert st["std"] == st["std_ideal" if kind == "ideal" else "std_butterworth"]
    mine = en50317_statistics(res.time, res.data["pantograph.F_contact"], 1.0, None, 20.0)
    assert st["std_butterworth"] == pytest.approx(mine["std_butterworth"], rel=1e-12)
    assert st["std_ideal"] == pytest.approx(mine["std_ideal"], rel=1e-12)
    assert 0.8 < st["std_butterworth"] / st["std_ideal"] < 1.0  # the Butterworth takes some of 10-20 Hz
    assert st["error_estimate"]["sigma_rel"] < 0.01  # the companion runs measured with the same filter
