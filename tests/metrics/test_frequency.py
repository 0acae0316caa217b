"""Frequency response and bandwidths from a chirp, against exact answers."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st
from known_systems import (
    chirp_record,
    exact_db_crossing,
    exact_phase_crossing,
    second_order_response,
)

from hilqual.errors import TraceError
from hilqual.metrics import (
    bandwidth_db,
    bandwidth_phase,
    chirp_metrics,
    fit_second_order_delay,
    frequency_response,
    magnitude_slope,
)

WN = 2 * np.pi * 10  # a 10 Hz plant, near the thesis's ≈ 11 Hz bandwidth [rad/s]
ZETAS = [0.1, 0.3, 0.5, 0.7, 1.0]


@pytest.fixture(scope="module", params=ZETAS)
def plain(request):
    """10 s linear chirp 0.5–50 Hz at 1 kHz, 1 % output noise, no delay."""
    zeta = request.param
    return zeta, chirp_record(WN, zeta)


@pytest.fixture(scope="module", params=ZETAS)
def delayed(request):
    """The same with a 9 ms transport delay."""
    zeta = request.param
    return zeta, chirp_record(WN, zeta, delay=0.009)


class TestKnownAnswers:
    def test_90deg_bandwidth_within_2_percent_of_wn(self, plain):
        # the phase of a 2nd-order system is −90° at exactly wn
        zeta, (t, u, y) = plain
        m = chirp_metrics(t, u, y)
        np.testing.assert_allclose(m.bandwidth_90deg_hz, WN / (2 * np.pi), rtol=0.02)

    def test_90deg_bandwidth_with_delay_within_3_percent(self, delayed):
        zeta, (t, u, y) = delayed
        m = chirp_metrics(t, u, y)
        exact = exact_phase_crossing(WN, zeta, 0.009)
        np.testing.assert_allclose(m.bandwidth_90deg_hz, exact, rtol=0.03)

    def test_3db_bandwidth_within_2_percent(self, plain):
        zeta, (t, u, y) = plain
        m = chirp_metrics(t, u, y)
        f_low = m.response.valid_frequency_hz[0]
        np.testing.assert_allclose(m.bandwidth_3db_hz, exact_db_crossing(WN, zeta, 0, f_low),
                                   rtol=0.02)

    def test_3db_bandwidth_with_delay_within_3_percent(self, delayed):
        zeta, (t, u, y) = delayed
        m = chirp_metrics(t, u, y)
        f_low = m.response.valid_frequency_hz[0]
        exact = exact_db_crossing(WN, zeta, 0.009, f_low)
        np.testing.assert_allclose(m.bandwidth_3db_hz, exact, rtol=0.03)

    def test_h1_estimate_matches_the_plant(self, delayed):
        # away from the sweep's ends the estimate is within a few % (transient/leakage)
        zeta, (t, u, y) = delayed
        fr = frequency_response(t, u, y)
        f = fr.valid_frequency_hz
        sel = (f > 1.0) & (f < 40.0)
        ratio = fr.response[fr.valid][sel] / second_order_response(f[sel], WN, zeta, 0.009)
        np.testing.assert_allclose(np.abs(ratio), 1.0, atol=0.05)
        np.testing.assert_allclose(np.degrees(np.angle(ratio)), 0.0, atol=3.0)
        assert np.all(fr.coherence[fr.valid] >= 0.8)

    def test_magnitude_slope_matches_the_exact_slope(self, plain):
        # least squares over the same bins on the exact response: within 1 dB/decade
        zeta, (t, u, y) = plain
        m = chirp_metrics(t, u, y)
        f = m.response.valid_frequency_hz
        sel = (f >= 2 * m.bandwidth_90deg_hz) & (f <= 10 * m.bandwidth_90deg_hz)
        exact = np.polyfit(np.log10(f[sel]),
                           20 * np.log10(np.abs(second_order_response(f[sel], WN, zeta))), 1)[0]
        np.testing.assert_allclose(m.magnitude_slope_db_per_decade, exact, atol=1.0)
        assert -45 < m.magnitude_slope_db_per_decade < -30  # towards −40 dB/decade

    def test_second_order_delay_fit(self, delayed):
        zeta, (t, u, y) = delayed
        fit = fit_second_order_delay(frequency_response(t, u, y))
        # 1 % noise and the few-% H1 error at the sweep's ends move the fit a little
        np.testing.assert_allclose(fit.natural_frequency_hz, 10.0, rtol=0.02)
        np.testing.assert_allclose(fit.damping_ratio, zeta, rtol=0.05)
        np.testing.assert_allclose(fit.delay_s, 0.009, atol=0.5e-3)
        np.testing.assert_allclose(fit.gain, 1.0, rtol=0.02)
        assert fit.fit_error < 0.05
        tf = fit.transfer_function()
        np.testing.assert_allclose(control.dcgain(tf), fit.gain, rtol=1e-9)

    def test_pure_delay(self):
        # e^{-s τ}: −90° at exactly 1 / (4 τ); the magnitude never drops
        t = np.arange(0.0, 10.0, 1e-3)
        u = scipy.signal.chirp(t, 0.5, 10.0, 50.0, phi=-90)
        y = np.concatenate([np.zeros(9), u[:-9]])
        y = y + 0.01 * np.random.default_rng(4).standard_normal(t.size)
        m = chirp_metrics(t, u, y)
        np.testing.assert_allclose(m.bandwidth_90deg_hz, 1 / (4 * 0.009), rtol=0.02)
        assert np.isnan(m.bandwidth_3db_hz)

    def test_logarithmic_chirp(self):
        t, u, y = chirp_record(WN, 0.5, method="logarithmic")
        m = chirp_metrics(t, u, y)
        np.testing.assert_allclose(m.bandwidth_90deg_hz, 10.0, rtol=0.02)

    def test_frd(self, plain):
        zeta, (t, u, y) = plain
        fr = frequency_response(t, u, y)
        frd = fr.to_frd()
        assert isinstance(frd, control.FrequencyResponseData)
        np.testing.assert_allclose(frd.omega, 2 * np.pi * fr.valid_frequency_hz)
        np.testing.assert_allclose(frd.frdata[0, 0], fr.response[fr.valid])

    def test_building_blocks_agree_with_chirp_metrics(self, plain):
        zeta, (t, u, y) = plain
        fr = frequency_response(t, u, y)
        m = chirp_metrics(t, u, y)
        np.testing.assert_allclose(bandwidth_phase(fr), m.bandwidth_90deg_hz)
        np.testing.assert_allclose(bandwidth_db(fr), m.bandwidth_3db_hz)
        b = m.bandwidth_90deg_hz
        np.testing.assert_allclose(magnitude_slope(fr, 2 * b, 10 * b),
                                   m.magnitude_slope_db_per_decade)

    def test_as_metrics_with_fit(self, delayed):
        zeta, (t, u, y) = delayed
        metrics = chirp_metrics(t, u, y, fit=True).as_metrics()
        assert metrics["bandwidth_90deg_hz"][1] == "Hz"
        assert metrics["bandwidth_3db_hz"][1] == "Hz"
        assert metrics["delay_s"][1] == "s"
        assert {"natural_frequency_hz", "damping_ratio", "fit_error",
                "magnitude_slope_db_per_decade"} <= set(metrics)


class TestEdgeCases:
    def test_phase_never_reaching_minus_90_gives_nan(self):
        # a first-order plant never passes −90°
        t = np.arange(0.0, 10.0, 1e-3)
        rng = np.random.default_rng(0)

        u = scipy.signal.chirp(t, 0.5, 10.0, 50.0, phi=-90)
        b, a = scipy.signal.bilinear([1.0], [1 / (2 * np.pi * 5), 1.0], fs=1000)
        y = scipy.signal.lfilter(b, a, u) + 0.01 * rng.standard_normal(t.size)
        m = chirp_metrics(t, u, y)
        assert np.isnan(m.bandwidth_90deg_hz)
        assert "never reaches -90°" in m.reasons["bandwidth_90deg_hz"]
        np.testing.assert_allclose(m.bandwidth_3db_hz, 5.0, rtol=0.03)  # −3 dB at the pole

    def test_magnitude_never_dropping_gives_nan(self):
        t = np.arange(0.0, 4.0, 1e-3)
        rng = np.random.default_rng(1)
        u = rng.standard_normal(t.size)
        m = chirp_metrics(t, u, 2 * u)
        assert np.isnan(m.bandwidth_3db_hz)
        assert "stays within -3 dB" in m.reasons["bandwidth_3db_hz"]
        np.testing.assert_allclose(m.low_frequency_gain, 2.0, rtol=1e-9)

    def test_record_too_short_for_lowest_frequency(self):
        t, u, y = chirp_record(WN, 0.5, duration=2.0, f0=0.5)
        with pytest.raises(TraceError, match="too short for the lowest frequency 0.5 Hz"):
            frequency_response(t, u, y, f_min_hz=0.5)

    def test_segment_too_short_for_lowest_frequency(self):
        t, u, y = chirp_record(WN, 0.5)
        with pytest.raises(TraceError, match="segment of 1 s is too short"):
            frequency_response(t, u, y, f_min_hz=0.5, segment_s=1.0)

    def test_tiny_record_is_an_error(self):
        t = np.arange(10) * 1e-3
        with pytest.raises(TraceError, match="too short for a spectral estimate"):
            frequency_response(t, np.sin(t), np.cos(t))

    def test_non_uniform_sampling_is_resampled(self):
        # 0.3-sample jitter on the time stamps: resampled onto the median period
        t, u, y = chirp_record(WN, 0.5, noise=0.0)
        rng = np.random.default_rng(2)
        jitter = t + rng.uniform(-0.3e-3, 0.3e-3, t.size) * (np.arange(t.size) % 7 == 3)
        m = chirp_metrics(jitter, u, y)
        np.testing.assert_allclose(m.bandwidth_90deg_hz, 10.0, rtol=0.02)

    def test_nan_input_names_the_column(self):
        t, u, y = chirp_record(WN, 0.5)
        u[100] = np.nan
        with pytest.raises(TraceError, match="key 'speed_cmd'.*NaN"):
            frequency_response(t, u, y, input_name="speed_cmd")


class TestOverPlants:
    @settings(max_examples=30, deadline=None)
    @given(fn=st.floats(3.0, 20.0), zeta=st.floats(0.1, 1.0), delay_ms=st.integers(0, 12),
           seed=st.integers(0, 2**16))
    def test_90deg_bandwidth_over_plants_and_noise(self, fn, zeta, delay_ms, seed):
        # 3 % tolerance with a delay, 2 % without
        wn = 2 * np.pi * fn
        t, u, y = chirp_record(wn, zeta, delay=delay_ms * 1e-3, seed=seed)
        m = chirp_metrics(t, u, y)
        np.testing.assert_allclose(m.bandwidth_90deg_hz,
                                   exact_phase_crossing(wn, zeta, delay_ms * 1e-3),
                                   rtol=0.03 if delay_ms else 0.02)
