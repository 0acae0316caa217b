"""Frequency and damping of a decaying transient against known damped sinusoids."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hilqual.metrics import oscillation_metrics

DT = 1e-3


def _boom_stop(fn, zeta, *, level=1.5e6, amplitude=2e5, noise=0.01, t_stop=0.5, seed=0,
               duration=None):
    """Pressure holding, then ringing down after a stop at ``t_stop`` (noise: share of A)."""
    wn = 2 * np.pi * fn
    duration = duration or t_stop + 8 / (zeta * wn)
    t = np.arange(0.0, duration, DT)
    tau = t - t_stop
    wd = wn * np.sqrt(1 - zeta**2)
    ring = np.where(tau > 0, np.exp(-zeta * wn * tau) * np.cos(wd * tau), 1.0)
    rng = np.random.default_rng(seed)
    return t, level + amplitude * ring + noise * amplitude * rng.standard_normal(t.size), wd


@pytest.mark.parametrize("fn, zeta", [(2.0, 0.05), (5.0, 0.1), (1.0, 0.02), (10.0, 0.3),
                                      (3.0, 0.5)])
def test_known_damped_sinusoid(fn, zeta):
    t, y, wd = _boom_stop(fn, zeta)
    m = oscillation_metrics(t, y)
    # 1 % noise over several periods: the least-squares fit is good to a fraction of a %
    np.testing.assert_allclose(m.frequency_hz, wd / (2 * np.pi), rtol=0.01)
    np.testing.assert_allclose(m.damping_ratio, zeta, rtol=0.05, atol=0.002)
    np.testing.assert_allclose(m.natural_frequency_hz, fn, rtol=0.01)
    np.testing.assert_allclose(m.log_decrement, 2 * np.pi * zeta / np.sqrt(1 - zeta**2),
                               rtol=0.05, atol=0.01)
    # the decay starts where the ringing leaves the 5-noise-std band around the plateau:
    # cos(wd τ) > 1 - 5 %, so within 0.316 / wd of the stop
    assert 0.5 <= m.t_start_s <= 0.5 + 0.32 / wd + DT
    # the peaks-only estimate (the fit's start) is rough: few, noise-jittered extrema
    np.testing.assert_allclose(m.peaks_frequency_hz, wd / (2 * np.pi), rtol=0.2)
    np.testing.assert_allclose(m.peaks_damping_ratio, zeta, rtol=0.3, atol=0.01)
    assert set(m.as_metrics()) >= {"frequency_hz", "damping_ratio"}


@settings(max_examples=30, deadline=None)
@given(fn=st.floats(1.0, 15.0), zeta=st.floats(0.02, 0.4), sign=st.sampled_from([-1, 1]),
       seed=st.integers(0, 2**16))
def test_over_frequencies_dampings_and_directions(fn, zeta, sign, seed):
    t, y, wd = _boom_stop(fn, zeta, amplitude=sign * 2e5, seed=seed)
    m = oscillation_metrics(t, y)
    # 2 %: at zeta 0.4 the ring lasts 8/(zeta wn), about 3 cycles, and 1 % noise moves the fitted
    # frequency by up to ~1 % (0.82 % the worst of 400 random draws, 1.03 % one draw seen);
    # the fixed examples above keep 1 %
    np.testing.assert_allclose(m.frequency_hz, wd / (2 * np.pi), rtol=0.02)
    np.testing.assert_allclose(m.damping_ratio, zeta, rtol=0.05, atol=0.002)


def test_non_uniform_sampling():
    t, y, wd = _boom_stop(4.0, 0.1, noise=0.0)
    keep = np.random.default_rng(5).uniform(size=t.size) > 0.3  # drop 30 % of samples
    keep[[0, -1]] = True
    m = oscillation_metrics(t[keep], y[keep])
    np.testing.assert_allclose(m.frequency_hz, wd / (2 * np.pi), rtol=1e-3)
    np.testing.assert_allclose(m.damping_ratio, 0.1, rtol=1e-2)


def test_window_limits_the_analysis():
    t, y, wd = _boom_stop(4.0, 0.1)
    y = np.where(t > 3.0, y + 5e5, y)  # a later event outside the window
    m = oscillation_metrics(t, y, window=(0.0, 2.9))
    np.testing.assert_allclose(m.frequency_hz, wd / (2 * np.pi), rtol=0.01)


def test_overdamped_gives_nan_with_reason():
    t = np.arange(0.0, 3.0, DT)
    y = 1.0 - (1 + 20 * t) * np.exp(-20 * t)  # critically damped: no ringing
    m = oscillation_metrics(t, y)
    assert np.isnan(m.frequency_hz) and np.isnan(m.damping_ratio)
    assert "no decaying oscillation" in m.reasons["damping_ratio"]


def test_noise_only_gives_nan():
    t = np.arange(0.0, 3.0, DT)
    y = np.random.default_rng(0).standard_normal(t.size)
    m = oscillation_metrics(t, y)
    assert np.isnan(m.frequency_hz)
    assert "frequency_hz" in m.reasons


def test_a_spike_into_a_floor_is_not_read_as_a_slow_oscillation():
    """A stop's pressure spike clamped at the vapour floor, decaying fast, with a small 5 Hz
    ring on top (B6 on the twin since the hoses keep their voids): three extrema, but not one
    damped sinusoid.  The fit used to slide to 0.027 Hz with zeta 1.00 -- a number that would
    have been read as B6's ring -- it is nan now, with the reason."""
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 3.5, DT)
    x = (1e6 + 8e6 * np.exp(-t / 0.02) + 1e6 * np.exp(-t / 0.15) * np.sin(2 * np.pi * 5 * t)
         + 2e4 * rng.standard_normal(t.size))
    x = np.where(t < 0.2, np.maximum(x, 0.0), x)
    m = oscillation_metrics(t, x)
    assert m.n_extrema >= 3
    assert np.isnan(m.frequency_hz) and np.isnan(m.damping_ratio)
    assert "not one damped sinusoid" in m.reasons["frequency_hz"]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.integers(-3, 3), max_size=40), st.sampled_from([-np.inf, -1.0, 0.0, 1.5]),
       st.sampled_from([0.5, 1.0, 0.37]))
def test_local_maxima_are_those_of_find_peaks(levels, height, scale):
    """Plateaus (equal neighbours), edges and the height bound as scipy.signal.find_peaks
    has them: the same indices, in the same dtype."""
    from scipy.signal import find_peaks

    from hilqual.metrics.oscillation import local_maxima

    x = scale * np.asarray(levels, dtype=float)
    want = find_peaks(x, height=height)[0]
    got = local_maxima(x, height)
    assert got.dtype == want.dtype
    np.testing.assert_array_equal(got, want)


def test_local_maxima_of_a_noisy_ring_match_find_peaks():
    from scipy.signal import find_peaks

    from hilqual.metrics.oscillation import local_maxima

    t, y, _ = _boom_stop(4.0, 0.05, noise=0.05)
    x = np.round(y - y.mean(), -3)  # plateaus where the rounding makes neighbours equal
    for height in (0.0, 2e4, 1e5):
        np.testing.assert_array_equal(local_maxima(x, height), find_peaks(x, height=height)[0])
        np.testing.assert_array_equal(local_maxima(-x, height), find_peaks(-x, height=height)[0])
    assert local_maxima(x, 2e4).size > 10


@settings(max_examples=60, deadline=None)
@given(amp=st.floats(-1e6, 1e6), rate=st.floats(0.0, 30.0), freq=st.floats(0.2, 60.0),
       phase=st.floats(-3.0, 3.0), offset=st.floats(-1e4, 1e4), seed=st.integers(0, 50))
def test_fit_jacobian_is_scipys_two_point_difference_to_the_bit(amp, rate, freq, phase, offset,
                                                                seed):
    """The fit's Jacobian, made from the residual's pieces, is the matrix least_squares'
    default '2-point' differences give (every element, and its memory order), so the fit
    takes the very same steps."""
    from scipy.optimize._numdiff import approx_derivative

    from hilqual.metrics.oscillation import _DampedSine

    tau = np.arange(1500) * DT
    xs = np.random.default_rng(seed).standard_normal(tau.size) * (abs(amp) + 1.0)
    model = _DampedSine(tau, xs)
    p = np.array([amp, rate, freq, phase, offset])
    f0 = model.residual(p)
    expected = approx_derivative(model.residual, p, method="2-point", f0=f0)
    got = model.jacobian(p.copy())
    assert got.shape == expected.shape and got.strides == expected.strides
    assert np.array_equal(got, expected)
    # the residual is unchanged by the Jacobian's stepped evaluations
    assert np.array_equal(model.residual(p), f0)
