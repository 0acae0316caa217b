"""Step metrics against known answers, python-control and invariance properties."""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from known_systems import DT, exact_crossing, exact_settling, first_order_step, second_order_step

from hilqual.errors import TraceError
from hilqual.metrics import detect_step_time, step_metrics

#: times are interpolated between samples: exact to well within one sample period
ONE_SAMPLE = DT


def _record(response, duration=3.0, pre=0.2, y0=0.0, y1=1.0):
    """A step at ``t_step`` (a sample time) from ``y0`` to ``y1`` shaped by ``response(τ)``."""
    t = np.arange(0.0, duration, DT)
    t_step = t[int(round(pre / DT))]
    y = y0 + (y1 - y0) * response(t - t_step)
    return t, y, t_step


class TestKnownAnswers:
    @pytest.mark.parametrize("band", [0.02, 0.05])
    def test_first_order(self, band):
        tc = 0.05
        t, y, ts = _record(lambda tau: first_order_step(tau, tc))
        m = step_metrics(t, y, t_step=ts, band=band)
        np.testing.assert_allclose(m.rise_time_s, tc * np.log(9), atol=ONE_SAMPLE)
        np.testing.assert_allclose(m.settling_time_s, tc * np.log(1 / band), atol=ONE_SAMPLE)
        np.testing.assert_allclose(m.delay_s, tc * np.log(1 / 0.99), atol=ONE_SAMPLE)
        assert m.overshoot_pct == 0.0 and m.undershoot_pct == 0.0

    @pytest.mark.parametrize("zeta", [0.1, 0.3, 0.5, 0.7, 0.9, 1.0, 1.5])
    @pytest.mark.parametrize("band", [0.02, 0.05])
    def test_second_order(self, zeta, band):
        wn = 2 * np.pi * 5
        slowest = wn * (zeta - np.sqrt(max(zeta**2 - 1, 0.0)))  # slowest decay rate [1/s]
        duration = 0.2 + 30 / slowest  # settled to e^-30 when the final window starts
        t, y, ts = _record(lambda tau: second_order_step(tau, wn, zeta), duration=duration)
        m = step_metrics(t, y, t_step=ts, band=band)

        def fun(x):
            return second_order_step(x, wn, zeta)

        t_end = duration - 0.2
        rise = exact_crossing(fun, 0.9, t_end) - exact_crossing(fun, 0.1, t_end)
        np.testing.assert_allclose(m.rise_time_s, rise, atol=ONE_SAMPLE)
        np.testing.assert_allclose(m.settling_time_s, exact_settling(fun, band, t_end),
                                   atol=ONE_SAMPLE)
        if zeta < 1:
            wd = wn * np.sqrt(1 - zeta**2)
            overshoot = 100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2))
            # the sampled peak is within DT/2 of the true one: r'' <= wn² there
            np.testing.assert_allclose(m.overshoot_pct, overshoot,
                                       atol=100 * 0.5 * wn**2 * (DT / 2) ** 2)
            np.testing.assert_allclose(m.peak_time_s, np.pi / wd, atol=ONE_SAMPLE / 2)
        else:  # no overshoot (but for the ~e^-30 still missing from the final value)
            np.testing.assert_allclose(m.overshoot_pct, 0.0, atol=1e-9)

    def test_pure_delay(self):
        delay = 0.0374  # not on a sample: the jump shows at the next sample
        t, y, ts = _record(lambda tau: (tau >= delay).astype(float))
        m = step_metrics(t, y, t_step=ts)
        np.testing.assert_allclose(m.delay_s, delay, atol=ONE_SAMPLE)
        np.testing.assert_allclose(m.settling_time_s, delay, atol=ONE_SAMPLE)
        np.testing.assert_allclose(m.rise_time_s, 0.0, atol=ONE_SAMPLE)

    def test_delayed_first_order_from_an_operating_point_down(self):
        # 500 -> 300 psi, a step down, 9 ms transport delay
        tc, delay = 0.02, 0.009
        t, y, ts = _record(lambda tau: first_order_step(tau, tc, delay), y0=500.0, y1=300.0)
        m = step_metrics(t, y, t_step=ts)
        np.testing.assert_allclose(m.initial_value, 500.0)
        np.testing.assert_allclose(m.final_value, 300.0)
        np.testing.assert_allclose(m.step_size, -200.0)
        np.testing.assert_allclose(m.delay_s, delay + tc * np.log(1 / 0.99), atol=ONE_SAMPLE)
        np.testing.assert_allclose(m.rise_time_s, tc * np.log(9), atol=ONE_SAMPLE)
        np.testing.assert_allclose(m.settling_time_s, delay + tc * np.log(50), atol=ONE_SAMPLE)
        np.testing.assert_allclose(m.peak_value, 300.0, atol=1e-6)

    def test_noisy_step_delay_is_above_the_noise(self):
        tc, delay, sigma = 0.02, 0.015, 0.5
        t, y, ts = _record(lambda tau: first_order_step(tau, tc, delay), y0=300.0, y1=500.0)
        y = y + sigma * np.random.default_rng(3).standard_normal(y.size)
        m = step_metrics(t, y, t_step=ts)
        np.testing.assert_allclose(m.noise_std, sigma, rtol=0.15)  # 200 samples: ~5 % std error
        # detectable once 200 (1 - exp(-τ/tc)) exceeds 5 σ (± noise): the exact crossing,
        # give or take two samples for a noise excursion near the threshold
        expected = delay + tc * np.log(1 / (1 - 5 * m.noise_std / 200))
        np.testing.assert_allclose(m.delay_s, expected, atol=2 * DT)
        # rise: the slope at 10 % and 90 % turns σ into a time error of σ / slope ≈ 0.5 ms
        np.testing.assert_allclose(m.rise_time_s, tc * np.log(9), atol=2 * DT)

    def test_steady_state_error_against_the_command(self):
        t, y, ts = _record(lambda tau: 0.95 * first_order_step(tau, 0.02), y0=0.0, y1=100.0)
        u = np.where(t >= ts, 100.0, 0.0)
        m = step_metrics(t, y, u=u)
        assert m.t_step_s == ts
        np.testing.assert_allclose(m.steady_state_error, 0.05, atol=1e-9)
        assert m.as_metrics()["steady_state_error"] == (m.steady_state_error, "1")


class TestAgreesWithPythonControl:
    @settings(max_examples=40, deadline=None)
    @given(fn=st.floats(0.5, 10.0), zeta=st.floats(0.1, 0.95))
    def test_step_info(self, fn, zeta):
        wn = 2 * np.pi * fn
        t = np.arange(0.0, 16 / (zeta * wn), DT)
        y = control.step_response(control.tf([wn**2], [1, 2 * zeta * wn, wn**2]), t).outputs
        ref = control.step_info(y, T=t)
        m = step_metrics(t, y)
        # python-control rounds each crossing up to the next sample: within one sample
        np.testing.assert_allclose(m.rise_time_s, ref["RiseTime"], atol=DT)
        # settling: ours interpolates the last exit from the band between two samples,
        # python-control reports the sample after the last one outside it: up to two samples
        # apart (fn = 1.7624 Hz, zeta = 0.2018: 1.759998 against 1.761 s)
        np.testing.assert_allclose(m.settling_time_s, ref["SettlingTime"], atol=2 * DT)
        np.testing.assert_allclose(m.overshoot_pct, ref["Overshoot"], atol=0.1)
        np.testing.assert_allclose(m.peak_time_s, ref["PeakTime"], atol=DT)


def _base(fn=3.0, zeta=0.4):
    return _record(lambda tau: second_order_step(tau, 2 * np.pi * fn, zeta, 0.004), duration=6.0)


TIMES = ("rise_time_s", "settling_time_s", "delay_s", "peak_time_s")


class TestProperties:
    @settings(max_examples=40, deadline=None)
    @given(scale=st.floats(1e-3, 1e4), offset=st.floats(-1e4, 1e4),
           zeta=st.floats(0.2, 0.9))
    def test_times_invariant_under_scale_and_offset(self, scale, offset, zeta):
        t, y, ts = _base(zeta=zeta)
        a, b = step_metrics(t, y, t_step=ts), step_metrics(t, scale * y + offset, t_step=ts)
        for name in TIMES:  # only rounding differs: far below a sample
            np.testing.assert_allclose(getattr(b, name), getattr(a, name), atol=1e-9)
        # the overshoot of a scaled and offset record: its rounding is that of the offset
        # against the scaled step (6554 / 0.001 at worst: 1e-9 relative, 2e-7 % of 34 %)
        np.testing.assert_allclose(b.overshoot_pct, a.overshoot_pct, rtol=1e-6, atol=1e-7)

    @settings(max_examples=40, deadline=None)
    @given(shift=st.integers(0, 300), zeta=st.floats(0.2, 0.9))
    def test_shifting_the_output_shifts_the_delay(self, shift, zeta):
        t, y, ts = _base(zeta=zeta)
        later = np.concatenate([np.full(shift, y[0]), y[: y.size - shift]])
        a, b = step_metrics(t, y, t_step=ts), step_metrics(t, later, t_step=ts)
        np.testing.assert_allclose(b.delay_s - a.delay_s, shift * DT, atol=1e-9)
        np.testing.assert_allclose(b.rise_time_s, a.rise_time_s, atol=1e-9)

    @settings(max_examples=40, deadline=None)
    @given(level=st.floats(100.0, 1000.0), size=st.floats(1.0, 500.0), zeta=st.floats(0.2, 1.2))
    def test_step_down_equals_mirrored_step_up(self, level, size, zeta):
        t, r, ts = _base(zeta=zeta)
        up = step_metrics(t, level + size * r, t_step=ts)
        down = step_metrics(t, level - size * r, t_step=ts)
        for name in (*TIMES, "overshoot_pct", "undershoot_pct"):
            np.testing.assert_allclose(getattr(down, name), getattr(up, name), atol=1e-9)
        np.testing.assert_allclose(down.step_size, -up.step_size, rtol=1e-9)


class TestEdgeCases:
    def test_never_settles_gives_nan_with_reason(self):
        t = np.arange(0.0, 3.0, DT)
        y = 1 - np.cos(2 * np.pi * 2 * t)  # undamped: oscillates to the end
        m = step_metrics(t, y)
        assert np.isnan(m.settling_time_s)
        assert "never settles" in m.reasons["settling_time_s"]
        assert "settling_time_s" in m.reason

    def test_no_step_within_noise(self):
        rng = np.random.default_rng(0)
        t = np.arange(0.0, 2.0, DT)
        y = 300 + rng.standard_normal(t.size)
        m = step_metrics(t, y, t_step=1.0)
        assert np.isnan(m.rise_time_s) and np.isnan(m.delay_s)
        assert "no step" in m.reasons["delay_s"]

    def test_nan_without_command_for_steady_state_error(self):
        t, y, ts = _base()
        m = step_metrics(t, y, t_step=ts)
        assert np.isnan(m.steady_state_error)
        assert "no command" in m.reasons["steady_state_error"]

    def test_non_uniform_sampling(self):
        # jittered sample times: crossings are still interpolated between neighbours
        rng = np.random.default_rng(1)
        t = np.sort(np.concatenate([[0.0], rng.uniform(0.0, 3.0, 3000)]))
        tc = 0.05
        y = first_order_step(t - 0.2, tc)
        m = step_metrics(t, y, t_step=0.2)
        worst = np.max(np.diff(t))  # "one sample" is the largest period here
        np.testing.assert_allclose(m.rise_time_s, tc * np.log(9), atol=worst)
        np.testing.assert_allclose(m.settling_time_s, tc * np.log(50), atol=worst)

    def test_step_time_after_the_record_is_an_error(self):
        t = np.arange(0.0, 1.0, DT)
        with pytest.raises(TraceError, match="key 'output'.*fewer than 3 samples"):
            step_metrics(t, t, t_step=5.0)

    def test_bad_band_is_an_error(self):
        t = np.arange(0.0, 1.0, DT)
        with pytest.raises(ValueError, match="band must be a fraction"):
            step_metrics(t, t, band=2.0)

    def test_constant_command_is_an_error(self):
        t = np.arange(0.0, 1.0, DT)
        with pytest.raises(TraceError, match="key 'cmd'.*constant"):
            detect_step_time(t, np.ones_like(t), name="cmd")

    def test_nan_in_output_names_the_column(self):
        t = np.arange(0.0, 1.0, DT)
        y = t.copy()
        y[10] = np.nan
        with pytest.raises(TraceError, match="key 'pressure_a_pa'.*NaN"):
            step_metrics(t, y, name="pressure_a_pa")

    def test_as_metrics_uses_design_names(self):
        t, y, ts = _base()
        metrics = step_metrics(t, y, t_step=ts, unit="psi").as_metrics()
        assert {"rise_time_s", "settling_time_s", "overshoot_pct", "delay_s",
                "steady_state_error"} <= set(metrics)
        assert metrics["settling_time_s"][1] == "s"
        assert metrics["peak_value"][1] == "psi"
