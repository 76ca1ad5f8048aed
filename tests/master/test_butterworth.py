"""The zero-phase Butterworth low-pass of the statistics, against scipy.signal's design and
sosfiltfilt (an independent implementation) and against its closed-form gain."""
import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt, sosfreqz

from orchestrator.butterworth import butterworth_sos, zero_phase

CASES = [(order, wn) for order in (1, 2, 3, 4, 5, 8) for wn in (0.002, 0.04, 0.16, 0.5, 0.9)]


@pytest.mark.parametrize("order, wn", CASES)
def test_the_design_is_scipys(order, wn):
    """The same frequency response to rounding: 1e-12 of its peak (1), 1e-10 at 0.002 of
    Nyquist, where poles within 0.006 of z = 1 amplify the coefficients' rounding by
    1 / (1 - |p|)^2, some 3e4."""
    _, ours = sosfreqz(butterworth_sos(order, wn), worN=512)
    _, theirs = sosfreqz(butter(order, wn, output="sos"), worN=512)
    assert np.max(np.abs(ours - theirs)) < (1e-10 if wn < 0.01 else 1e-12)


@pytest.mark.parametrize("order, wn", CASES)
@pytest.mark.parametrize("n", [40, 5001])
def test_the_zero_phase_filter_is_scipys_sosfiltfilt(order, wn, n):
    """A random walk about 150 N, filtered both ways, agrees to 1e-10 of its largest value:
    the recursion's rounding near the unit circle (order 8 at 0.002 of Nyquist) is what
    separates them; at EN 50317's settings (order 4, 20 Hz at 250 Hz to 1 kHz) it is 1e-13."""
    x = 150.0 + np.random.default_rng(order * 7 + n).normal(size=n).cumsum()
    ours, theirs = zero_phase(butterworth_sos(order, wn), x), sosfiltfilt(butter(order, wn, output="sos"), x)
    tol = 1e-13 if (order, wn) in ((4, 0.04), (4, 0.16)) else 1e-10
    assert np.max(np.abs(ours - theirs)) <= tol * np.max(np.abs(theirs))


def test_a_long_record_at_en50317_settings():
    x = 150.0 + np.random.default_rng(3).normal(size=400_001).cumsum()
    ours, theirs = zero_phase(butterworth_sos(4, 0.04), x), sosfiltfilt(butter(4, 0.04, output="sos"), x)
    assert np.max(np.abs(ours - theirs)) <= 1e-13 * np.max(np.abs(theirs))


def test_the_gain_is_the_closed_form_one():
    """A long harmonic comes out scaled by the squared gain of the digital Butterworth,
    1 / (1 + (tan(pi f / fs) / tan(pi fc / fs))^(2 N)) (the bilinear transform's, exact):
    1/2 at the cut-off, 1 to 1e-8 at a tenth of it, 1.4e-4 at three times it; measured by
    the std over whole periods away from the ends, to 1e-6."""
    fs, fc, order = 1000.0, 20.0, 4
    t = np.arange(200_000) / fs
    sos = butterworth_sos(order, fc / (fs / 2))
    for f in (fc, fc / 10, 3 * fc):
        gain = 1.0 / (1.0 + (np.tan(np.pi * f / fs) / np.tan(np.pi * fc / fs)) ** (2 * order))
        y = zero_phase(sos, np.sin(2 * np.pi * f * t))[50_000:150_000]
        assert np.sqrt(2.0) * y.std() == pytest.approx(gain, rel=1e-6), f


def test_a_constant_stays_constant_and_a_short_record_is_refused():
    sos = butterworth_sos(4, 0.16)
    assert np.allclose(zero_phase(sos, np.full(100, 157.3)), 157.3, rtol=0, atol=1e-11)
    with pytest.raises(ValueError, match="more than 15 samples"):
        zero_phase(sos, np.ones(15))
    with pytest.raises(ValueError, match="between 0 and the Nyquist"):
        butterworth_sos(4, 1.0)
