"""Modes of a linear model: s = ln(z)/T, frequency, damping, participation, tracking."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hilqual.analysis.linearize import LinearModel
from hilqual.analysis.modes import DEADBEAT_Z, match_mode, modes, motor_hose_mode

PERIOD_S = 0.004  # [s]


def model_of(a: np.ndarray, names) -> LinearModel:
    n = a.shape[0]
    return LinearModel(a=a, b=np.zeros((n, 1)), c=np.zeros((1, n)), d=np.zeros((1, 1)), state_names=tuple(names),
                       input_names=("u",), output_names=("y",), state_scales=np.ones(n), steps=4,
                       step_s=PERIOD_S / 4, at_s=0.0, state_values=np.zeros(n), output_values=np.zeros(1))


def oscillator(sigma: float, omega: float) -> np.ndarray:
    """Period map of x' = [[-sigma, -omega], [omega, -sigma]] x over one period."""
    c, s = math.cos(omega * PERIOD_S), math.sin(omega * PERIOD_S)
    return math.exp(-sigma * PERIOD_S) * np.array([[c, -s], [s, c]])


@settings(max_examples=60, deadline=None)
@given(sigma=st.floats(0.05, 200.0), frequency=st.floats(0.2, 120.0))
def test_frequency_and_damping_of_a_known_pair(sigma, frequency):
    """A pair s = -sigma +- i omega below the period's Nyquist frequency (125 Hz) comes back
    as frequency omega / 2 pi and damping sigma / |s| (rtol 1e-9: a logarithm and a root)."""
    omega = 2 * math.pi * frequency
    found, deadbeat = modes(model_of(oscillator(sigma, omega), ("speed_a_rad_s", "pressure_hose_a_pa")))
    assert deadbeat == 0 and len(found) == 1
    np.testing.assert_allclose(found[0].frequency_hz, frequency, rtol=1e-9)
    np.testing.assert_allclose(found[0].damping_ratio, sigma / math.hypot(sigma, omega), rtol=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-0.99, 0.99), min_size=3, max_size=6).filter(
    lambda v: min(np.diff(sorted(v))) > 0.05 and min(np.abs(v)) > 0.01), st.integers(0, 2**31 - 1))
def test_participation_sums_to_one_and_is_invariant_under_state_scaling(values, seed):
    """p_ki = |w_ik v_ki| normalised: sums to 1 per mode, and a change of units (diagonal
    similarity) does not change it (distinct eigenvalues, a repeated one has no unique
    eigenvectors; none near the deadbeat threshold)."""
    rng = np.random.default_rng(seed)
    n = len(values)
    basis = rng.normal(size=(n, n)) + 3 * np.eye(n)
    a = basis @ np.diag(values) @ np.linalg.inv(basis)
    names = [f"x{i}" for i in range(n)]
    first = modes(model_of(a, names))[0]
    scale = np.diag(rng.uniform(0.1, 10.0, n))
    second = modes(model_of(np.linalg.inv(scale) @ a @ scale, names))[0]
    for m in first:
        np.testing.assert_allclose(m.participation.sum(), 1.0, rtol=1e-12)
    by_z = sorted(first, key=lambda m: m.z.real), sorted(second, key=lambda m: m.z.real)
    for m1, m2 in zip(*by_z):
        np.testing.assert_allclose(m1.participation, m2.participation, atol=1e-8)


def test_deadbeat_modes_are_counted_not_listed():
    a = np.zeros((3, 3))
    a[0, 0] = 0.5
    a[1, 2] = 1.0  # a two-step delay line: z = 0 twice (defective)
    found, deadbeat = modes(model_of(a, ("x", "ring_0", "ring_1")))
    assert deadbeat == 2 and len(found) == 1
    assert found[0].z == pytest.approx(0.5)
    assert DEADBEAT_Z < 0.5


def test_the_motor_hose_mode_is_the_pair_of_speed_and_pressure():
    """Two oscillators: the one on the port's speed and hose pressure is its motor-hose mode."""
    a = np.zeros((4, 4))
    a[:2, :2] = oscillator(3.0, 2 * math.pi * 6.0)
    a[2:, 2:] = oscillator(30.0, 2 * math.pi * 40.0)
    found, _ = modes(model_of(a, ("speed_a_rad_s", "pressure_hose_a_pa", "moog_spool", "moog_spool_rate_1_s")))
    mode = motor_hose_mode(found, "a")
    np.testing.assert_allclose(mode.frequency_hz, 6.0, rtol=1e-9)
    assert motor_hose_mode(found, "b") is None


def test_a_mode_is_tracked_across_a_small_change():
    names = ("speed_a_rad_s", "pressure_hose_a_pa", "moog_spool", "moog_spool_rate_1_s")

    def pair(f_motor):
        a = np.zeros((4, 4))
        a[:2, :2] = oscillator(3.0, 2 * math.pi * f_motor)
        a[2:, 2:] = oscillator(3.0, 2 * math.pi * 6.5)  # a close frequency on other states
        return modes(model_of(a, names))[0]

    reference = motor_hose_mode(pair(6.0), "a")
    tracked, similarity = match_mode(reference, pair(6.8))  # now nearer the other mode's 6.5 Hz
    assert similarity > 0.99
    np.testing.assert_allclose(tracked.frequency_hz, 6.8, rtol=1e-9)
