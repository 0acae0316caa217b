"""The tolerance tube (hilqual.metrics.tube) on known answers: a trace against itself, a
shifted copy, a spike, the corners of a step, and the tube against brute force."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hilqual.errors import TraceError
from hilqual.metrics.tube import tube_bounds, tube_compare

DT = 1e-3                      # 1 kHz, as every trace of the rig
T = np.round(np.arange(0, 4.0 + DT / 2, DT), 9)
TOL_T, TOL_Y = 0.010, 0.05     # ±10 ms, ±0.05 signal units


def _step(at: float) -> np.ndarray:
    """0 before ``at``, 1 from the first sample at or after it (a one-sample rise)."""
    return (T >= at - 1e-9).astype(float)


def _compare(reference, run, **kwargs):
    return tube_compare(T, reference, T, run, time_tolerance=kwargs.get("dt", TOL_T),
                        value_tolerance=kwargs.get("dy", TOL_Y))


@pytest.mark.parametrize("signal", [np.sin(2 * np.pi * 3 * T), _step(1.0),
                                    np.random.default_rng(0).standard_normal(T.size)])
def test_a_trace_against_itself_stays_inside_even_with_a_zero_tube(signal):
    for dt, dy in ((TOL_T, TOL_Y), (0.0, 0.0)):
        result = _compare(signal, signal, dt=dt, dy=dy)
        assert result.passed and result.n_outside == 0 and np.isnan(result.first_exit_s)
        assert result.max_excess == 0.0 and result.first_exit_side == ""
    assert result.nrmse_pct == 0.0


def test_a_copy_shifted_by_more_than_the_time_tolerance_leaves_at_the_shift():
    late = _step(1.0 + 2 * TOL_T)            # the reference steps at 1 s, the copy 20 ms later
    result = _compare(_step(1.0), late)
    # the tube's lower edge reaches the new level once the last old sample (0.999 s) is
    # more than 10 ms behind: the copy, still at 0 there, leaves at 1.010 s
    assert not result.passed and result.first_exit_side == "below"
    assert result.first_exit_s == pytest.approx(1.0 + TOL_T)
    assert result.first_exit_value == 0.0
    assert result.first_exit_edge == pytest.approx(1.0 - TOL_Y)
    assert result.n_outside == round(TOL_T / DT)      # 1.010 ... 1.019 s
    # within the time tolerance, either way, it stays inside
    for shift in (-0.9 * TOL_T, 0.9 * TOL_T, TOL_T):
        assert _compare(_step(1.0), _step(1.0 + shift)).passed, shift


def test_a_spike_of_three_value_tolerances_leaves_at_the_spike():
    reference = 0.2 * np.sin(2 * np.pi * 0.25 * T)       # slow: 0.3 mV/ms, far below dy/dt
    spiked = reference.copy()
    k = int(np.flatnonzero(np.isclose(T, 2.5))[0])
    spiked[k] += 3 * TOL_Y
    result = _compare(reference, spiked)
    assert not result.passed and result.first_exit_side == "above"
    assert result.first_exit_s == pytest.approx(2.5) == result.max_excess_s
    assert result.n_outside == 1
    # 3 dy above the reference, the tube's edge at most dy plus the reference's rise in 10 ms
    rise = np.max(np.abs(np.diff(reference))) * TOL_T / DT
    assert 2 * TOL_Y - rise <= result.max_excess <= 2 * TOL_Y
    assert _compare(reference, reference + 0.9 * TOL_Y).passed     # below dy: inside


def test_the_tube_of_a_step_is_open_from_the_time_tolerance_before_to_after_it():
    t0 = 1.0
    reference = _step(t0)
    probe = np.array([t0 - TOL_T - 2 * DT, t0 - TOL_T, t0 - TOL_T / 2, t0 - DT, t0,
                      t0 + TOL_T / 2, t0 + TOL_T - DT, t0 + TOL_T, t0 + TOL_T + 2 * DT])
    lower, upper = tube_bounds(T, reference, probe, time_tolerance=TOL_T, value_tolerance=TOL_Y)
    # upper: the new level as soon as the window reaches the step (t0 - 10 ms) ...
    assert upper == pytest.approx([TOL_Y, 1 + TOL_Y, 1 + TOL_Y, 1 + TOL_Y, 1 + TOL_Y,
                                   1 + TOL_Y, 1 + TOL_Y, 1 + TOL_Y, 1 + TOL_Y])
    # ... lower: the old level until the window has left it (t0 - 1 ms + 10 ms)
    assert lower == pytest.approx([-TOL_Y, -TOL_Y, -TOL_Y, -TOL_Y, -TOL_Y, -TOL_Y, -TOL_Y,
                                   1 - TOL_Y, 1 - TOL_Y])
    # the naive tube (the reference ± dy at the same time) is closed at the corner:
    naive_upper = np.interp(t0 - TOL_T / 2, T, reference) + TOL_Y
    assert naive_upper == pytest.approx(TOL_Y) and upper[2] == pytest.approx(1 + TOL_Y)
    # between samples the edge follows the rectangle's corner along the one-sample rise
    mid = tube_bounds(T, reference, [t0 - TOL_T - DT / 2], time_tolerance=TOL_T,
                      value_tolerance=TOL_Y)[1]
    assert mid == pytest.approx([0.5 + TOL_Y])


def test_a_run_that_stops_early_or_goes_beyond_the_reference_leaves():
    reference = np.sin(T)
    short = tube_compare(T, reference, T[:2000], reference[:2000], time_tolerance=TOL_T,
                         value_tolerance=TOL_Y)
    assert not short.passed and short.first_exit_side == "ends early"
    assert short.first_exit_s == pytest.approx(T[1999])
    t_long = np.round(np.arange(0, 5.0, DT), 9)
    long = tube_compare(T, reference, t_long, np.sin(t_long), time_tolerance=TOL_T,
                        value_tolerance=TOL_Y)
    assert long.first_exit_side == "outside the reference's time span"
    assert long.first_exit_s == pytest.approx(T[-1] + TOL_T + DT)
    nan_run = reference.copy()
    nan_run[3000] = np.nan
    gone = _compare(reference, nan_run)
    assert gone.first_exit_side == "nan" and gone.first_exit_s == pytest.approx(3.0)
    assert gone.max_excess == np.inf


def test_nrmse_is_the_rms_error_over_the_reference_range():
    reference = _step(2.0)
    result = _compare(reference, reference + 0.01)
    assert result.nrmse_pct == pytest.approx(1.0)
    flat = _compare(np.zeros(T.size), np.zeros(T.size))
    assert np.isnan(flat.nrmse_pct) and "constant" in flat.reasons["tube_nrmse_pct"]


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match=">= 0"):
        tube_bounds(T, T, T, time_tolerance=-1.0, value_tolerance=0.0)
    with pytest.raises(TraceError, match="NaN"):
        _compare(np.full(T.size, np.nan), T)
    with pytest.raises(TraceError, match="samples"):
        tube_compare(T, T, T, T[:-1], time_tolerance=0.0, value_tolerance=0.0)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=3, max_size=40),
       st.lists(st.floats(0.05, 2.0), min_size=39, max_size=39),
       st.floats(0.0, 3.0), st.floats(0.0, 1.0))
def test_the_edges_are_the_extremes_of_the_reference_over_the_window(ys, gaps, dt, dy):
    """Brute force: the reference's extreme over [t - dt, t + dt] sampled densely."""
    y = np.array(ys)
    t = np.concatenate([[0.0], np.cumsum(gaps[:y.size - 1])])
    probe = np.linspace(t[0] - dt, t[-1] + dt, 57)
    lower, upper = tube_bounds(t, y, probe, time_tolerance=dt, value_tolerance=dy)
    for p, lo, hi in zip(probe, lower, upper):
        s = np.clip(np.concatenate([np.linspace(p - dt, p + dt, 2001),
                                    t[(t >= p - dt) & (t <= p + dt)]]), t[0], t[-1])
        values = np.interp(s, t, y)
        assert hi == pytest.approx(values.max() + dy, abs=1e-9)
        assert lo == pytest.approx(values.min() - dy, abs=1e-9)
