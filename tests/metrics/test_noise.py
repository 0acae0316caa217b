"""Noise share over a steady window."""

from __future__ import annotations

import numpy as np
import pytest

from hilqual.errors import TraceError
from hilqual.metrics import noise_share

AVAILABLE = 19.5  # [N·m]


def test_gaussian_noise_share():
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 10.0, 1e-3)
    sigma = 0.1
    torque = 3.0 + sigma * rng.standard_normal(t.size)
    m = noise_share(t, torque, AVAILABLE)
    # the sample std of N = 10 000 normal values has a relative std error 1/sqrt(2N) = 0.7 %
    np.testing.assert_allclose(m.std, sigma, rtol=4 / np.sqrt(2 * t.size))
    np.testing.assert_allclose(m.share_pct, 100 * m.std / AVAILABLE)
    np.testing.assert_allclose(m.mean, 3.0, atol=4 * sigma / np.sqrt(t.size))
    assert m.as_metrics(prefix="torque_") == {"torque_noise_share_pct": (m.share_pct, "%")}


def test_window_and_linear_detrend():
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 10.0, 1e-3)
    y = np.where(t < 5, 100 * np.sin(t), 2.0 * t) + 0.05 * rng.standard_normal(t.size)
    m = noise_share(t, y, 10.0, window=(5.0, None), detrend="linear")
    np.testing.assert_allclose(m.std, 0.05, rtol=0.05)  # the ramp is removed, not counted
    constant = noise_share(t, y, 10.0, window=(5.0, None))
    assert constant.std > 1.0  # about its mean, the ramp dominates
    assert m.window_s[0] >= 5.0 and m.n_samples == np.count_nonzero(t >= 5.0)


def test_errors():
    t = np.arange(0.0, 1.0, 1e-3)
    with pytest.raises(ValueError, match="full_scale must be positive"):
        noise_share(t, t, -1.0)
    with pytest.raises(ValueError, match="detrend must be one of"):
        noise_share(t, t, 1.0, detrend="cubic")
    with pytest.raises(TraceError, match="key 'window'.*fewer than 2 samples"):
        noise_share(t, t, 1.0, window=(5.0, 6.0))


# ----------------------------------------------------------------------------- sensor noise
FULL_SCALE = 3000.0  # [psi] the thesis rig's transducers (p. 33)
T2 = np.arange(0.0, 2.0, 1e-3)  # a 2 s hold at 1 kHz


def test_sensor_noise_of_two_lines_on_white_noise():
    """Fig. 16's shape: two spectral lines (24 and 75 Hz) over white noise, on a drifting
    operating point: the lines are found to within a Welch bin (1 Hz), the drift is no noise."""
    from hilqual.metrics import sensor_noise

    rng = np.random.default_rng(2)
    y = (300.0 + 20.0 * T2 + 3.0 * np.sin(2 * np.pi * 24.0 * T2)
         + 2.0 * np.sin(2 * np.pi * 75.0 * T2) + 1.0 * rng.standard_normal(T2.size))
    m = sensor_noise(T2, y, FULL_SCALE)
    assert abs(m.line_low_hz - 24.0) <= 1.0 and abs(m.line_high_hz - 75.0) <= 1.0
    # peak-to-peak: the two lines' 2 x (3 + 2) at most, plus the noise's tails
    assert 8.0 < m.peak_to_peak < 10.0 + 2 * 4.0
    np.testing.assert_allclose(m.share_fs_pct, 100 * m.peak_to_peak / FULL_SCALE)


def test_peak_to_peak_of_a_cosine_on_a_ramp():
    from hilqual.metrics import sensor_noise

    y = 500.0 - 40.0 * T2 + 15.0 * np.cos(2 * np.pi * 30.0 * T2)
    m = sensor_noise(T2, y, FULL_SCALE)
    # 60 whole periods: no least-squares slope of their own, the ramp removed exactly
    np.testing.assert_allclose(m.peak_to_peak, 30.0, rtol=2e-3)
    np.testing.assert_allclose(m.share_fs_pct, 1.0, rtol=2e-3)


def test_a_broad_resonance_is_no_line():
    """Noise through a lightly damped 12 Hz mode (a loop's resonance, several Hz wide) beside a
    true 40 Hz line and a weaker 90 Hz line: the lines are the two narrow spikes."""
    from scipy.signal import lfilter

    from hilqual.metrics import sensor_noise

    rng = np.random.default_rng(4)
    t = np.arange(0.0, 4.0, 1e-3)
    w, zeta, dt = 2 * np.pi * 12.0, 0.15, 1e-3
    r, theta = np.exp(-zeta * w * dt), w * dt * np.sqrt(1 - zeta**2)
    mode = lfilter([1.0], [1.0, -2 * r * np.cos(theta), r * r], rng.standard_normal(t.size))
    y = 0.2 * mode + 1.0 * np.sin(2 * np.pi * 40.0 * t) + 0.5 * np.sin(2 * np.pi * 90.0 * t)
    m = sensor_noise(t, y, FULL_SCALE)
    assert abs(m.line_low_hz - 40.0) <= 1.0 and abs(m.line_high_hz - 90.0) <= 1.0


def test_sensor_noise_edge_cases():
    from hilqual.metrics import sensor_noise

    with pytest.raises(ValueError, match="full_scale"):
        sensor_noise(T2, np.zeros_like(T2), 0.0)
    m = sensor_noise(T2, np.full(T2.size, 300.0), FULL_SCALE, window=(0.5, 1.5))
    assert m.peak_to_peak == 0.0 and m.n_samples == 1001
    assert np.isnan(m.line_low_hz) and np.isnan(m.line_high_hz)  # a flat reading: no lines
