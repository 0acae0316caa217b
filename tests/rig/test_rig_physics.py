"""The pure physics functions against their defining equations."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hilqual.rig.physics import (
    displacement_factor,
    effective_bulk_modulus,
    leakage_factor,
    regularized_orifice_flow,
    series_restriction_flow,
    spool_opening,
)


@settings(max_examples=50, deadline=None)
@given(dp=st.floats(-3e7, 3e7), k=st.floats(1e-8, 1e-6), r=st.floats(1e7, 1e10), kt=st.floats(0.0, 1e14))
def test_series_restriction_satisfies_its_equation(dp, k, r, kt):
    q, slope = series_restriction_flow(dp, k, r, kt)
    # dp = Q^2/k^2 + R Q + K Q^2 (signed)
    back = math.copysign(q * q / k**2 + kt * q * q, q) + r * q
    np.testing.assert_allclose(back, dp, rtol=1e-9, atol=1e-6)
    assert slope > 0 and slope <= 1.0 / r + 1e-30  # finite slope, at most the laminar one


def test_orifice_is_turbulent_far_from_zero_and_laminar_near_it():
    k, dpt = 3e-7, 1e5
    q, _ = regularized_orifice_flow(1.5e6, k, dpt)
    np.testing.assert_allclose(q, k * math.sqrt(1.5e6), rtol=3e-3)  # 0.2 % from the (dpt/dp)^2 term
    q_small, slope = regularized_orifice_flow(0.0, k, dpt)
    assert q_small == 0.0 and math.isfinite(slope)


def test_displacement_ripple_has_unit_mean_and_stated_peak_to_peak():
    theta = np.linspace(0.0, 2 * math.pi, 200001)
    f = np.array([displacement_factor(a, 10.0, 0.1) for a in theta])
    np.testing.assert_allclose(f.mean(), 1.0, atol=1e-4)
    np.testing.assert_allclose(f.max() - f.min(), 0.1, rtol=1e-3)


def test_leakage_window_is_periodic_per_tooth():
    a = 0.3
    np.testing.assert_allclose(leakage_factor(a, 10.0, 3.0, 12.0, 0.0), leakage_factor(a + 2 * math.pi / 10, 10.0, 3.0, 12.0, 0.0))
    assert leakage_factor(0.0, 10.0, 3.0, 12.0, 0.0) == 4.0


@settings(max_examples=30, deadline=None)
@given(a=st.floats(0.0, 0.9), theta=st.floats(0.0, 2 * math.pi))
def test_once_per_rev_leakage_is_its_stated_first_harmonic(a, theta):
    """The eccentricity term adds ``a cos(theta)`` to the leakage factor: one period per
    revolution, zero mean, so the mean leakage is the tooth-mesh model's alone."""
    np.testing.assert_allclose(leakage_factor(theta, 10.0, 0.5, 12.0, a) - leakage_factor(theta, 10.0, 0.5, 12.0, 0.0),
                               a * math.cos(theta), atol=1e-12)
    revolution = np.linspace(0.0, 2 * math.pi, 4001)[:-1]
    mean = np.mean([leakage_factor(x, 10.0, 0.5, 12.0, a) - leakage_factor(x, 10.0, 0.5, 12.0, 0.0) for x in revolution])
    assert abs(mean) < 1e-9


def test_spool_deadband():
    overlap = 0.5 / 3.0  # 0.5 V of a 3 V stroke (R14)
    assert spool_opening(0.16, overlap, 1.5) == 0.0
    assert spool_opening(-1.0, overlap, 1.5) == 1.0
    np.testing.assert_allclose(spool_opening(0.5, overlap, 1.0), (0.5 - overlap) / (1 - overlap))
    np.testing.assert_allclose(spool_opening(0.5, overlap, 1.5), ((0.5 - overlap) / (1 - overlap)) ** 1.5)


def test_bulk_modulus_softens_toward_vacuum():
    assert effective_bulk_modulus(1e5, 1e9, 8e5) < 0.2e9 < effective_bulk_modulus(1e7, 1e9, 8e5)
