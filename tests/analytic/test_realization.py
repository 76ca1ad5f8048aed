"""Time-domain realisation of the ASM2 receptances against the closed form (Eqs. 15-17)."""
from dataclasses import replace

import numpy as np
import pytest
from tests.helpers.harmonic import hold_factor, lock_in

import catenary_model as cm
from catenary_model.realization import ASM2Realization, fit_receptance

SEED = cm.SEED_ASM2


def _dense_errors(fit, v, L):
    f = np.linspace(0.5, 20.0, 20001) + 1.7e-5  # a grid the fit never saw
    fcr = cm.realization.resonance_frequency_hz(SEED, v)
    f = np.sort(np.concatenate([f, fcr + np.linspace(-0.05, 0.05, 2001) + 3e-6]))
    h11, h12, h21 = cm.receptances(2 * np.pi * f, v, L, SEED)
    H = {"11": h11, "12": h12, "21": h21}[fit.which]
    Hf = fit(2 * np.pi * f)
    sig = np.abs(H) >= 1e-2 * np.abs(h11)
    mag = np.max(np.abs(np.abs(Hf[sig]) / np.abs(H[sig]) - 1))
    ph = np.max(np.abs(np.angle(Hf[sig] / H[sig])))
    absolute = np.max(np.abs(Hf - H) / np.abs(h11))
    return mag, ph, absolute


@pytest.mark.parametrize("which,L", [("11", 0.0), ("12", 25.0), ("21", 25.0), ("12", 200.0), ("21", 200.0)])
def test_fits_match_closed_form_at_300(which, L):
    """1 % in magnitude and 0.01 rad in phase asked; the fits reach ~3e-4 (measured on a
    grid 20 times denser than the fit's, around the moving-frame resonance too)."""
    v = 300 / 3.6
    fit = fit_receptance(SEED, v, which, L)
    mag, ph, absolute = _dense_errors(fit, v, L)
    assert mag < 1e-3 and ph < 1e-3
    assert absolute < 1e-3  # where the coupling is below 1 % of H11, absolutely
    assert np.all(fit.model.poles.real < 0)


@pytest.mark.slow
@pytest.mark.parametrize("vk", [200, 250, 350])
@pytest.mark.parametrize("which,L", [("11", 0.0), ("12", 25.0), ("21", 25.0), ("12", 200.0), ("21", 200.0)])
def test_fits_match_closed_form_all_speeds(vk, which, L):
    fit = fit_receptance(SEED, vk / 3.6, which, L)
    mag, ph, absolute = _dense_errors(fit, vk / 3.6, L)
    assert mag < 1e-3 and ph < 1e-3 and absolute < 1e-3


@pytest.mark.parametrize("which", [pytest.param("12", marks=pytest.mark.slow), "21"])
def test_fits_far_apart(which):
    """600 m apart at 250 km/h the coupling above the moving-frame resonance is a delay line of
    ~2.8 s (behind) or ~7.6 s (ahead) that has lost only a few percent at 1 Hz and is very
    dispersive near the resonance; the check error is sharply minimal a few percent under
    the smallest group delay, with other local minima, and the delay search's fall-back
    scan finds it (without it the behind fit was 1.6 times |H| off)."""
    v = 250 / 3.6
    fit = fit_receptance(SEED, v, which, 600.0)
    mag, ph, absolute = _dense_errors(fit, v, 600.0)
    assert fit.max_error < 1e-3 and mag < 1e-3 and ph < 1e-3 and absolute < 1e-3


def test_a_fit_far_off_the_closed_form_is_refused(monkeypatch):
    """A realisation refuses a coupling fit more than FIT_REFUSAL times its tolerance off."""
    import catenary_model.realization.stepper as st
    good = st.fit_receptance

    def poor(params, v, which="11", L=0.0, tol=1e-3):
        fit = good(params, v, which, L, tol=tol)
        return fit if which == "11" else replace(fit, max_error=0.5)

    monkeypatch.setattr(st, "fit_receptance", poor)
    with pytest.raises(cm.ParameterError, match=r"^the receptance between contact points 1 and 2 \(200 m apart\) "
                                                 r"could not be fitted at 83.3333 m/s: error 0.5 with 40 pole pairs"):
        ASM2Realization(SEED, 300 / 3.6, offsets=(200.0, 0.0))


@pytest.mark.parametrize("hold", ["quadratic", "foh", "zoh"])
def test_time_domain_response_is_the_receptance(hold):
    """Drive the stepped model with a multisine force at point 1 and read both points."""
    v, L, h = 300 / 3.6, 25.0, 1e-3
    R = ASM2Realization(SEED, v, 2, L, h=h, mean_forces=(100.0, 100.0), hold=hold)
    freqs = np.array([0.5, 1.5, 3.0, 7.0, 10.0, 14.0, 20.0])
    phases = np.arange(freqs.size)
    n = 50_000
    t = np.arange(1, n + 1) * h
    w = np.empty((n, 2))
    for k in range(n):
        ts = t[k] - h if hold == "zoh" else t[k]  # foh, quadratic: the value at the end of the step
        F = 100.0 + 10.0 * np.sum(np.cos(2 * np.pi * freqs * ts + phases))
        R.set_inputs([F, 100.0])
        w[k] = R.step(h)
    sel = t > 15.0
    om = 2 * np.pi * freqs
    drive = 10.0 * np.exp(1j * phases) * hold_factor(om, h, hold)
    got11 = lock_in(t[sel], w[sel, 0], freqs) / drive
    got21 = lock_in(t[sel], w[sel, 1], freqs) / drive
    h11, _, h21 = cm.receptances(om, v, L, SEED)
    # zoh: the staircase's aliases add ~(w h)^2 / 12 at 20 Hz (7e-4), not in hold_factor
    tol = 2e-3 if hold == "zoh" else 1e-4
    assert np.max(np.abs(got11 / h11 - 1)) < tol
    assert np.max(np.abs(got21 / h21 - 1)) < tol


def test_starts_in_steady_state_under_the_mean_force():
    v, L = 250 / 3.6, 37.0
    R = ASM2Realization(SEED, v, 2, L, h=1e-3, mean_forces=(120.0, 150.0))
    ref = np.array([120 * cm.H11(0, v, SEED) + 150 * cm.H12(0, v, L, SEED),
                    120 * cm.H21(0, v, L, SEED) + 150 * cm.H11(0, v, SEED)]).real
    assert np.allclose(R.outputs(), ref, rtol=1e-4)
    for _ in range(2000):
        R.set_inputs([120.0, 150.0])
        out = R.step(1e-3)
    assert np.allclose(out, R.outputs()) and np.allclose(out, ref, rtol=1e-4)


def test_state_save_restore_is_exact():
    R = ASM2Realization(SEED, 300 / 3.6, 2, 200.0, h=1e-3, mean_forces=(150.0, 150.0))
    rng = np.random.default_rng(1)
    for _ in range(500):
        R.set_inputs(150 + rng.normal(0, 10, 2))
        R.step(1e-3)
    s = R.get_state()
    u = 150 + rng.normal(0, 10, (300, 2))
    first = [R.set_inputs(x) or R.step(1e-3) for x in u]
    R.set_state(s)
    second = [R.set_inputs(x) or R.step(1e-3) for x in u]
    assert np.array_equal(np.array(first), np.array(second))


def _polynomial_run(model, steps, p, warmup=10, h0=1e-3):
    """The outputs after ``warmup`` steps of ``h0`` then ``steps``, the input sampled from
    the polynomial ``p`` of time."""
    t = 0.0
    for h in [h0] * warmup + list(steps):
        t += h
        model.set_inputs([p(t)] * len(model.input_names))
        y = model.step(h)
    return t, y


@pytest.mark.parametrize("hold, p", [("foh", lambda t: 150 + 400 * t),
                                     ("quadratic", lambda t: 150 + 400 * t - 900 * t * t)])
def test_steps_of_any_size_integrate_a_held_polynomial_exactly(hold, p):
    """Once the hold's samples are all on the polynomial (after the warm-up), the input it
    reconstructs is the polynomial whatever the steps, wherever its samples sit: runs with
    different steps to the same time end in the same state (to rounding)."""
    runs = [[1e-3] * 40, [2e-3, 5e-4, 5e-4, 1e-3] * 10, [5e-4] * 20 + [2e-3] * 15]
    ends = [_polynomial_run(ASM2Realization(SEED, 300 / 3.6, 1, mean_forces=(150, 150), hold=hold), r, p)
            for r in runs]
    assert all(abs(t - ends[0][0]) < 1e-12 for t, _ in ends)
    for _, y in ends[1:]:
        np.testing.assert_allclose(y, ends[0][1], rtol=1e-10)


def test_steps_of_any_size_with_delayed_responses():
    """Two pantographs: once the step changes the delay lines keep each sample's time and the
    delayed responses integrate the hold's pieces exactly, so for forces linear in time (which
    the first-order and quadratic holds represent exactly) steps of 1, 0.5, 2 and 0.8 ms give
    the outputs of steady 1 ms steps to rounding (1e-12 of the largest; 3e-14 measured); a
    state of the timed history, restored twice, continues the same way both times."""
    def F(t):
        return np.array([150 + 30 * t, 140 - 20 * t])

    for hold in ("foh", "quadratic"):
        runs = []
        for plan in ([(1e-3, 1.2)], [(1e-3, 0.3), (0.5e-3, 0.5), (2e-3, 0.8), (0.8e-3, 1.2)]):
            R = ASM2Realization(SEED, 300 / 3.6, offsets=(40.0, 0.0), mean_forces=(150.0, 140.0), hold=hold)
            t = 0.0
            for h, end in plan:
                for _ in range(round((end - t) / h)):
                    t += h
                    R.set_inputs(F(t))
                    R.step(h)
                if end == 0.5:
                    saved, t_saved = R.get_state(), t
            runs.append(R.outputs())
        assert np.abs(runs[1] - runs[0]).max() < 1e-12 * np.abs(runs[0]).max()
    R.set_state(saved)  # before the 2 ms steps, restored after the 0.8 ms ones
    t = t_saved
    for _ in range(150):
        t += 2e-3
        R.set_inputs(F(t))
        R.step(2e-3)
    again = R.outputs()
    R.set_state(saved)
    for _ in range(150):
        t_saved += 2e-3
        R.set_inputs(F(t_saved))
        R.step(2e-3)
    assert np.array_equal(R.outputs(), again)


def test_speed_above_wave_speed_refused():
    with pytest.raises(cm.ParameterError, match="wave speed"):
        fit_receptance(SEED, 150.0)
