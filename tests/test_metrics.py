"""tsmc.metrics against signals whose measures are known in closed form.

Every expected value below is derived by hand in the test (a sine's RMS, its total variation
per period, the discrete orthogonality of sines sampled over whole periods, ...), never taken
from a previous run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tsmc import metrics

FS = 1000.0  # sampling rate of the synthetic signals [Hz]


def _time(duration: float, fs: float = FS) -> np.ndarray:
    """Samples t_k = k / fs, k = 0 .. duration*fs - 1 (whole periods for integer-Hz tones)."""
    return np.arange(round(duration * fs)) / fs


def _sine(t: np.ndarray, amplitude: float, freq: float) -> np.ndarray:
    return amplitude * np.sin(2 * math.pi * freq * t)


# --- hf_fraction --------------------------------------------------------------------------


def test_hf_fraction_of_a_pure_low_tone_is_near_zero():
    t = _time(5.0)
    u = _sine(t, 3.0, 10.0)[:, None]
    assert metrics.hf_fraction(t, u, cutoff=50.0)[0] < 0.01


def test_hf_fraction_of_a_pure_high_tone_is_near_one():
    t = _time(5.0)
    u = _sine(t, 3.0, 200.0)[:, None]
    assert metrics.hf_fraction(t, u, cutoff=50.0)[0] > 0.99


@pytest.mark.parametrize(("a", "b"), [(1.0, 1.0), (2.0, 1.0), (1.0, 3.0), (5.0, 0.5)])
def test_hf_fraction_of_two_tones_is_the_high_tones_share_of_the_power(a, b):
    # Power of a sin is a²/2: the fraction above 50 Hz is b²/(a² + b²).
    t = _time(5.0)
    u = (_sine(t, a, 10.0) + _sine(t, b, 200.0))[:, None]
    expected = b**2 / (a**2 + b**2)
    assert metrics.hf_fraction(t, u, cutoff=50.0)[0] == pytest.approx(expected, abs=0.01)


def test_hf_fraction_is_per_column_and_ignores_the_mean():
    t = _time(5.0)
    low = 100.0 + _sine(t, 1.0, 10.0)  # a large offset must not count as energy
    high = -7.0 + _sine(t, 1.0, 200.0)
    fractions = metrics.hf_fraction(t, np.column_stack([low, high]), cutoff=50.0)
    assert fractions.shape == (2,)
    assert fractions[0] < 0.01 and fractions[1] > 0.99


@pytest.mark.parametrize("value", [0.0, 4.0, -2.5])
def test_hf_fraction_of_an_exactly_averaged_constant_is_nan(value):
    t = _time(2.0)
    u = np.full((len(t), 2), value)
    assert np.all(np.isnan(metrics.hf_fraction(t, u)))


@pytest.mark.parametrize("value", [4.2, 0.1])
def test_hf_fraction_of_any_constant_is_nan(value):
    t = _time(2.0)
    u = np.full((len(t), 2), value)
    assert np.all(np.isnan(metrics.hf_fraction(t, u)))


def test_hf_fraction_window_start_excludes_an_earlier_burst():
    t = _time(6.0)
    u = _sine(t, 1.0, 10.0)
    u[t < 1.0] += _sine(t[t < 1.0], 5.0, 200.0)  # a chattering transient before 1 s
    u = u[:, None]
    # Untapered, the burst would hold 12.5 / (12.5 + 3) of the energy; the Hann taper
    # w = sin²(πt/6) weights the window's first second down, yet it still counts: its energy
    # is 12.5 ∫₀¹ w² dt and the tone's (1/2) ∫₀⁶ w² dt = 9/8, with ∫ sin⁴ x dx =
    # 3x/8 - sin(2x)/4 + sin(4x)/32 (measured 0.12785, the closed form 0.12783).
    x = math.pi / 6
    burst = 12.5 * 6 / math.pi * (3 * x / 8 - math.sin(2 * x) / 4 + math.sin(4 * x) / 32)
    expected = burst / (burst + 9 / 8)
    with_burst = metrics.hf_fraction(t, u, window_start=0.0)[0]
    without = metrics.hf_fraction(t, u, window_start=1.0)[0]
    assert with_burst == pytest.approx(expected, rel=2e-3)
    assert without < 0.01
    assert with_burst > 10 * without


# --- rms, max_abs ---------------------------------------------------------------------------


@pytest.mark.parametrize(("amplitude", "freq"), [(1.0, 1.0), (2.5, 5.0), (0.1, 50.0)])
def test_rms_of_a_sine_over_whole_periods_is_amplitude_over_root_two(amplitude, freq):
    t = _time(2.0)  # an integer number of periods: the sampled mean of sin² is exactly 1/2
    x = _sine(t, amplitude, freq)[:, None]
    assert metrics.rms(t, x)[0] == pytest.approx(amplitude / math.sqrt(2), rel=1e-12)


def test_rms_of_columns_is_per_column():
    t = _time(1.0)
    x = np.column_stack([np.full(len(t), -3.0), _sine(t, 2.0, 4.0)])
    np.testing.assert_allclose(metrics.rms(t, x), [3.0, math.sqrt(2.0)], rtol=1e-12)


def test_max_abs_takes_the_largest_magnitude_of_either_sign():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    x = np.array([[1.0, -5.0], [3.0, 2.0], [-4.0, 0.0], [0.5, 4.9]])
    np.testing.assert_array_equal(metrics.max_abs(t, x), [4.0, 5.0])


def test_window_start_excludes_earlier_samples_from_rms_and_max_abs():
    t = _time(4.0)
    x = np.full((len(t), 1), 0.5)
    x[t < 2.0] = 100.0  # transient
    x[t == 1.999] = -1000.0
    assert metrics.max_abs(t, x, window_start=2.0)[0] == 0.5
    assert metrics.rms(t, x, window_start=2.0)[0] == pytest.approx(0.5, rel=1e-15)
    assert metrics.max_abs(t, x, window_start=0.0)[0] == 1000.0
    # The sample exactly at window_start is in the window.
    x[t == 2.0] = 7.0
    assert metrics.max_abs(t, x, window_start=2.0)[0] == 7.0


def test_a_window_after_the_last_sample_gives_nan_not_a_number_of_nothing():
    t = _time(1.0)
    x = np.ones((len(t), 2))
    assert np.all(np.isnan(metrics.rms(t, x, window_start=5.0)))
    assert np.all(np.isnan(metrics.max_abs(t, x, window_start=5.0)))
    assert np.all(np.isnan(metrics.total_variation_per_second(t, x, window_start=5.0)))
    assert np.all(np.isnan(metrics.hf_fraction(t, x, window_start=5.0)))
    # An integral over an empty interval is zero.
    np.testing.assert_array_equal(metrics.control_effort(t, x, window_start=5.0), [0.0, 0.0])


# --- total variation ------------------------------------------------------------------------


@pytest.mark.parametrize(("amplitude", "freq"), [(1.0, 1.0), (3.0, 2.0), (0.5, 10.0)])
def test_total_variation_of_a_sine_is_four_amplitude_times_frequency(amplitude, freq):
    # Each period goes 0 → A → -A → 0: a variation of 4A per period, 4Af per second.
    t = _time(4.0)
    u = _sine(t, amplitude, freq)[:, None]
    tv = metrics.total_variation_per_second(t, u)[0]
    assert tv == pytest.approx(4 * amplitude * freq, rel=2e-3)


def test_total_variation_of_sample_rate_switching_is_two_k_times_fs():
    # u = ±K alternating: every step changes u by 2K, fs steps per second.
    K = 7.0
    t = _time(1.0)
    u = (K * (-1.0) ** np.arange(len(t)))[:, None]
    tv = metrics.total_variation_per_second(t, u)[0]
    assert tv == pytest.approx(2 * K * FS, rel=1e-12)


def test_total_variation_of_a_constant_is_zero_and_window_start_drops_the_step():
    t = _time(3.0)
    u = np.where(t < 1.0, 0.0, 5.0)[:, None]  # one step of 5 at t = 1 s
    assert metrics.total_variation_per_second(t, u, window_start=1.0)[0] == 0.0
    whole = metrics.total_variation_per_second(t, u, window_start=0.0)[0]
    assert whole == pytest.approx(5.0 / t[-1], rel=1e-12)


# --- control effort -------------------------------------------------------------------------


def test_control_effort_of_a_constant_is_c_squared_times_duration():
    c, T = -3.0, 2.5
    t = np.linspace(0.0, T, 2501)
    u = np.full((len(t), 1), c)
    assert metrics.control_effort(t, u)[0] == pytest.approx(c**2 * T, rel=1e-12)


def test_control_effort_of_a_sine_over_whole_periods_is_a_squared_t_over_two():
    A, f, T = 4.0, 3.0, 2.0
    t = np.linspace(0.0, T, 2001)  # both ends included: the trapezoid rule is exact here
    u = _sine(t, A, f)[:, None]
    assert metrics.control_effort(t, u)[0] == pytest.approx(A**2 * T / 2, rel=1e-9)


def test_control_effort_window_start_integrates_from_there():
    t = np.linspace(0.0, 4.0, 4001)
    u = np.where(t < 1.0, 100.0, 2.0)[:, None]
    # From 1 s to 4 s at u = 2: 4 * 3 = 12.
    assert metrics.control_effort(t, u, window_start=1.0)[0] == pytest.approx(12.0, rel=1e-9)


# --- final_time_below -----------------------------------------------------------------------


def test_settle_time_is_the_first_sample_below_tol_of_a_decaying_signal():
    # e^{-t} < 0.1 for t > ln 10 = 2.302585...: the first 1 ms sample after it is 2.303 s.
    t = _time(5.0)
    x = np.exp(-t)[:, None]
    expected = math.ceil(math.log(10.0) * FS) / FS
    assert metrics.final_time_below(t, x, 0.1) == pytest.approx(expected, abs=1e-12)
    assert expected == pytest.approx(2.303)


def test_settle_time_of_a_signal_that_dips_and_comes_back_is_the_later_entry():
    t = _time(4.0)
    x = np.where((t < 1.0) | ((t >= 2.0) & (t < 3.0)), 1.0, 0.0)[:, None]
    assert metrics.final_time_below(t, x, 0.5) == pytest.approx(3.0, abs=1e-12)


def test_settle_time_is_nan_when_the_signal_is_never_below_or_ends_above():
    t = _time(2.0)
    never = np.full((len(t), 1), 2.0)
    assert math.isnan(metrics.final_time_below(t, never, 1.0))
    ends_above = np.where(t < 1.9, 0.0, 2.0)[:, None]
    assert math.isnan(metrics.final_time_below(t, ends_above, 1.0))
    at_tol = np.full((len(t), 1), 1.0)  # |x| < tol is strict
    assert math.isnan(metrics.final_time_below(t, at_tol, 1.0))


def test_settle_time_of_a_signal_always_below_is_the_first_sample():
    t = 0.5 + _time(1.0)
    x = np.full((len(t), 2), 0.001)
    assert metrics.final_time_below(t, x, 0.01) == 0.5


def test_settle_time_uses_the_magnitude_so_negative_excursions_count():
    t = _time(2.0)
    x = np.where(t < 1.5, -3.0, 0.0)[:, None]
    assert metrics.final_time_below(t, x, 0.5) == pytest.approx(1.5, abs=1e-12)


def test_per_column_settle_times_and_the_joint_one_is_their_latest():
    t = _time(4.0)
    x = np.column_stack(
        [
            np.where(t < 1.0, 1.0, 0.0),  # settles at 1 s
            np.where(t < 2.5, -1.0, 0.0),  # settles at 2.5 s
            np.where(t < 3.9, 0.0, 1.0),  # ends above: never
        ]
    )
    per_column = metrics.final_time_below(t, x, 0.5, all_columns=False)
    assert per_column.shape == (3,)
    np.testing.assert_allclose(per_column[:2], [1.0, 2.5], atol=1e-12)
    assert math.isnan(per_column[2])
    assert math.isnan(metrics.final_time_below(t, x, 0.5))  # all together: never
    joint = metrics.final_time_below(t, x[:, :2], 0.5)
    assert isinstance(joint, float)
    assert joint == pytest.approx(2.5, abs=1e-12)


# --- windows that do not start at t = 0, tones that do not fit the window -------------------


@pytest.mark.parametrize(("amplitude", "freq"), [(1.0, 1.0), (3.0, 2.0), (0.5, 10.0)])
def test_total_variation_over_a_window_from_one_to_four_seconds_is_four_a_f(amplitude, freq):
    """Divided by the window's length (3 s), not by its end time (4 s).

    Every default run's window starts at 2 s, where the wrong divisor would shrink every
    reported TV by (T - 2)/T.
    """
    t = np.arange(4001) / FS  # 0 .. 4 s, both ends sampled: the window [1, 4] is 3 s long
    u = _sine(t, amplitude, freq)[:, None]
    u[t < 1.0] = 50.0 * (-1.0) ** np.arange(1000)[:, None]  # chattering before the window
    tv = metrics.total_variation_per_second(t, u, window_start=1.0)[0]
    # Whole periods, and every extremum at a sample (1/(4f) is a multiple of 1 ms): exact.
    assert tv == pytest.approx(4 * amplitude * freq, rel=1e-9)


def test_hf_fraction_of_a_low_tone_that_does_not_fit_the_window_stays_below_the_cutoff():
    """10.37 Hz over 1.037 s (10.75 periods) has no energy above 50 Hz.

    Untapered, the window's cut-off ends leak 3e-3 of the energy above 50 Hz; the Hann taper
    leaves ~1e-10.
    """
    t = _time(1.037)
    u = np.sin(2 * math.pi * 10.37 * t + 0.4)[:, None]
    assert metrics.hf_fraction(t, u, cutoff=50.0)[0] < 1e-6


def test_hf_fraction_of_two_tones_that_do_not_fit_the_window_is_the_high_tones_share():
    # Powers 1/2 and 0.5²/2: a fraction 0.25 / 1.25 = 0.2 above 50 Hz (measured 0.199993;
    # untapered 0.2024).
    t = _time(1.037)
    u = np.sin(2 * math.pi * 10.37 * t + 0.4) + 0.5 * np.sin(2 * math.pi * 203.3 * t + 1.1)
    assert metrics.hf_fraction(t, u[:, None], cutoff=50.0)[0] == pytest.approx(0.2, abs=2e-4)


def test_hf_fraction_of_a_ramp_is_zero_not_the_sawtooth_of_its_periodic_extension():
    """A slow drift is not chattering.

    Untapered, the DFT sees the mean-removed ramp as a sawtooth, whose k-th harmonic has
    power ∝ 1/k²: 6/(π² · 50) = 0.012 of it above 50 Hz over 1 s. Tapered, the ends go to
    zero smoothly and the spectrum falls off as 1/f⁶ (measured 1e-9).
    """
    t = _time(1.0)
    u = np.column_stack([3.0 * t - 1.0, -0.2 * t])
    np.testing.assert_array_less(metrics.hf_fraction(t, u, cutoff=50.0), 1e-6)


@pytest.mark.parametrize("duration", [1.0, 2.0])
def test_hf_fraction_of_a_tone_exactly_at_the_cutoff_counts_only_the_part_above_it(duration):
    """Energy at exactly f_c is not above it: a 50 Hz tone has 1/6 of its energy above 50 Hz.

    The Hann taper spreads a whole-period tone over its bin m (amplitude 1/2 of the
    untapered one) and bins m ± 1 (1/4 each): powers 4 : 1 : 1, of which only bin m + 1 is
    above the cutoff — 1/6 (counting f >= f_c: 5/6).
    """
    t = _time(duration)
    u = _sine(t, 2.0, 50.0)[:, None]
    assert metrics.hf_fraction(t, u, cutoff=50.0)[0] == pytest.approx(1 / 6, abs=1e-3)


def test_hf_fraction_leaves_the_dc_bin_out_of_the_total():
    """The tapered signal's DC bin is not energy of u (its mean was removed).

    A cosine of one period per window, tapered by w = (1 - cos θ)/2, becomes
    cos θ/2 - 1/4 - cos 2θ/4: powers N²/16 at DC, N²/16 at bin 1 and N²/64 at bin 2, so 5/64
    above 0 Hz; a 200 Hz sine of the same amplitude has 6/64. Above 50 Hz: 6/11 of the
    energy above 0 Hz; with the DC bin in the total it would be 6/15.
    """
    t = _time(1.0)
    u = (np.cos(2 * math.pi * t) + _sine(t, 1.0, 200.0))[:, None]
    assert metrics.hf_fraction(t, u, cutoff=50.0)[0] == pytest.approx(6 / 11, rel=1e-3)


# --- worst ------------------------------------------------------------------------------------


def test_worst_counts_an_infinite_value_as_the_worst_and_leaves_nan_out() -> None:
    """Gap: worst was never given an infinite value, and it dropped inf with NaN.

    A joint whose measure blew up (inf) is the table's worst joint; NaN is a joint without a
    value (an empty window, an input without a limit) and is left out.
    """
    assert metrics.worst([1.0, math.inf, math.nan]) == math.inf
    assert metrics.worst(np.array([0.5, 2.0, math.nan])) == 2.0
    assert metrics.worst((-math.inf, -3.0)) == -3.0
    assert math.isnan(metrics.worst([math.nan, math.nan]))
    assert math.isnan(metrics.worst([]))


def test_spectrum_peaks_at_each_tone_with_its_amplitude_and_is_what_hf_fraction_counts():
    """One spectrum: the control figure draws it and the HF fraction sums its squares."""
    t = np.arange(0.0, 2.0, 1e-3)
    u = 3.0 * np.sin(2 * np.pi * 20.0 * t) + 0.5 * np.sin(2 * np.pi * 200.0 * t) + 7.0
    freqs, amplitude = metrics.spectrum(t, u[:, None])
    assert freqs[0] == 0.0 and amplitude.shape == (freqs.size, 1)
    for f, a in ((20.0, 3.0), (200.0, 0.5)):
        k = int(np.argmin(np.abs(freqs - f)))
        assert freqs[k] == pytest.approx(f) and amplitude[k, 0] == pytest.approx(a, rel=2e-3)
    # The share of the energy above 50 Hz: that of the 0.5 tone, 0.25 / (9 + 0.25), tapered.
    assert metrics.hf_fraction(t, u[:, None])[0] == pytest.approx(0.25 / 9.25, rel=1e-3)
    assert metrics.spectrum(t[:3], u[:3, None])[0].size == 0


def test_hf_fraction_is_not_measured_at_100_hz_or_below():
    """Review of issue 22: at 80 Hz no frequency is above 50 Hz, and HF read 0 ("smooth")."""
    t = np.arange(0.0, 2.0, 1 / 80)
    banging = np.where(np.arange(t.size) % 2 == 0, 30.0, -30.0)[:, None]
    assert np.isnan(metrics.hf_fraction(t, banging)[0])
    t = np.arange(0.0, 2.0, 1 / 120)  # 60 Hz Nyquist: the same signal is all above 50 Hz
    banging = np.where(np.arange(t.size) % 2 == 0, 30.0, -30.0)[:, None]
    assert metrics.hf_fraction(t, banging)[0] > 0.99
