"""Whole-record health (requirement H1) on signals with known answers."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hilqual.metrics.health import (
    DECAY_RATIO,
    decay_check,
    decay_problem,
    envelope,
    full_scale_problem,
    nan_problem,
    record_health,
    saturation_problem,
    with_quiet,
)

DT = 1e-3
T = np.arange(0.0, 6.0, DT)


def test_envelope_of_a_sinusoid_is_its_amplitude():
    # 5 Hz over 1 s: five whole periods of a cosine, which has no least-squares slope over
    # them (a sine has: -6 A / (5 pi) per second, and the envelope would read 1.13 A)
    t = T[:1000]
    y = 3.0 * np.cos(2 * np.pi * 5.0 * t)
    # rtol: 1000 samples of whole periods miss symmetry by one sample, a small slope
    np.testing.assert_allclose(envelope(t, y), 3.0, rtol=5e-3)


@given(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3))
@settings(max_examples=25, deadline=None)
def test_envelope_removes_a_straight_line(offset, slope):
    """Half the peak-to-peak after the least-squares line: a ramp has none, and a ramp under a
    sinusoid of whole periods leaves the sinusoid's amplitude."""
    t = T[:1000]
    ramp = offset + slope * t
    np.testing.assert_allclose(envelope(t, ramp), 0.0, atol=1e-9 * (1 + abs(offset) + abs(slope)))
    wave = 0.5 * np.cos(2 * np.pi * 7.0 * t)
    np.testing.assert_allclose(envelope(t, ramp + wave), 0.5, rtol=5e-3)


@given(st.floats(0.2, 3.0), st.floats(2.0, 30.0))
@settings(max_examples=25, deadline=None)
def test_a_decaying_oscillation_passes_and_a_sustained_one_fails(rate, frequency):
    """Envelope ratio over 1 s is exp(-rate): passes when below 0.5 (rate > ln 2)."""
    decaying = np.exp(-rate * T) * np.sin(2 * np.pi * frequency * T)
    problem = decay_problem(T, decaying, last_change_s=0.0, floor=1e-9, name="y")
    # a margin around ln 2: the peak-to-peak of a decaying sinusoid over a window of a few
    # periods is set by its first peak in the window
    if rate > np.log(1 / DECAY_RATIO) * 1.15:
        assert problem is None
    elif rate < np.log(1 / DECAY_RATIO) * 0.85:
        assert problem is not None and problem.check == "oscillation"
    sustained = np.sin(2 * np.pi * frequency * T)
    problem = decay_problem(T, sustained, last_change_s=0.0, floor=0.5, name="y")
    assert problem.check == "oscillation" and problem.t_start_s == pytest.approx(T[-1] - 2.0)


def test_an_oscillation_at_most_the_floor_passes():
    y = 0.1 * np.sin(2 * np.pi * 6.0 * T)
    assert decay_problem(T, y, last_change_s=0.0, floor=0.2, name="y") is None
    assert decay_problem(T, y, last_change_s=0.0, floor=0.05, name="y") is not None


def test_a_record_too_short_after_the_last_change_cannot_be_judged():
    problem = decay_problem(T, np.zeros_like(T), last_change_s=4.5, floor=1.0, name="y")
    assert problem.check == "record" and "1.5 s after" in problem.reason
    # exactly two windows after the change (the last sample stands for one period): judged
    assert decay_problem(T, np.zeros_like(T), last_change_s=4.0, floor=1.0,
                         name="y") is None


def test_saturation_counts_only_outside_the_settling_windows():
    torque = np.zeros_like(T)
    torque[(T >= 1.0) & (T < 1.5)] = 19.5  # saturated only while settling after a change
    problem, share = saturation_problem(T, torque, limit=19.5, change_times=[0.0, 1.0], name="tq")
    assert problem is None and share == 0.0
    torque[(T >= 3.0) & (T < 3.7)] = -19.5  # 0.7 s of 5.0 s counted: 14 %
    problem, share = saturation_problem(T, torque, limit=19.5, change_times=[0.0, 1.0], name="tq")
    assert problem.check == "saturation"
    np.testing.assert_allclose(share, 100 * 0.7 / 5.0, atol=0.05)  # ±1 sample on each edge
    assert problem.t_start_s == pytest.approx(3.0) and problem.t_end_s == pytest.approx(3.699)


def test_full_scale_for_more_than_5_ms_in_a_row():
    y = np.zeros_like(T)
    y[2000:2005] = 100.0  # 5 samples = 5 ms: allowed
    assert full_scale_problem(T, y, full_scale=100.0, name="p") is None
    y[3000:3006] = 100.0  # 6 ms in a row
    problem = full_scale_problem(T, y, full_scale=100.0, name="p")
    assert problem.check == "full_scale" and "6 ms in a row" in problem.reason
    assert problem.t_start_s == pytest.approx(3.0)


def test_nan_is_a_problem():
    y = np.zeros_like(T)
    y[10] = np.nan
    assert nan_problem(T, y, name="p").check == "nan"
    assert nan_problem(T, np.zeros_like(T), name="p") is None


def test_record_health_collects_every_problem():
    calm = np.exp(-3 * T) * np.sin(2 * np.pi * 5 * T)
    ringing = np.sin(2 * np.pi * 5 * T)
    result = record_health(T, oscillation={"calm": (calm, 0.01), "ringing": (ringing, 0.01)},
                           torque={"tq": (np.full_like(T, 19.5), 19.5)},
                           full_scale={"p": (np.zeros_like(T), 100.0, 0.0)}, change_times=[1.0])
    assert not result.passed
    assert {(p.check, p.signal) for p in result.problems} == {("oscillation", "ringing"),
                                                             ("saturation", "tq")}
    healthy = record_health(T, oscillation={"calm": (calm, 0.01)}, torque={}, full_scale={},
                            change_times=[1.0])
    assert healthy.passed and healthy.problems == ()


def test_a_failure_in_the_quiet_rerun_is_a_limit_cycle_and_in_the_record_an_oscillation():
    ringing = np.cos(2 * np.pi * 5 * T)
    for record, check in (("quiet", "limit_cycle"), ("record", "oscillation")):
        found, problem = decay_check(T, ringing, last_change_s=0.0, floor=0.5, name="p",
                                     record=record)
        assert problem.check == check and record in problem.reason
        assert found.record == record and not found.passed
        np.testing.assert_allclose([found.envelope_last, found.envelope_before], 1.0, rtol=5e-3)


def test_with_quiet_fails_when_either_record_fails():
    ringing = np.sin(2 * np.pi * 5 * T)
    calm = np.zeros_like(T)
    record = record_health(T, oscillation={"p": (0.1 * ringing, 0.3)}, torque={},
                           full_scale={}, change_times=[1.0])
    quiet = record_health(T, oscillation={"p": (0.1 * ringing, 0.01)}, torque={},
                          full_scale={}, change_times=[1.0], record="quiet")
    assert record.passed and not quiet.passed
    both = with_quiet(record, quiet)
    assert not both.passed and [p.check for p in both.problems] == ["limit_cycle"]
    assert [c.record for c in both.decay] == ["record", "quiet"]
    still = record_health(T, oscillation={"p": (calm, 0.01)}, torque={}, full_scale={},
                          change_times=[1.0], record="quiet")
    assert with_quiet(record, still).passed
