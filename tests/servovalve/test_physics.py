"""Known answers and properties of the servo-valve rig's pure physics functions."""

import math

import numpy as np
from hypothesis import given, strategies as st

from hilqual.servovalve.physics import (
    land_flow,
    line_pressure_drop,
    meter_pressure_drop,
    metered_flow,
    opening_for_flow,
    spool_acceleration,
    split_flow_demand,
)
from hilqual.units import ureg

LPM = ureg.Quantity(1, "L/min").m_as("m^3/s")  # [m^3/s]
BAR = 1e5  # [Pa]
K = 38 * LPM / math.sqrt(35 * BAR)  # a 38 l/min land rated at 35 bar (the rig file's)
TRANSITION = 1 * BAR


def test_rated_land_passes_its_rated_flow():
    flow, slope = land_flow(1.0, 35 * BAR, K, 0.0, TRANSITION)
    # the laminar floor (a thousandth of the orifice's laminar resistance) costs < 1e-4
    np.testing.assert_allclose(flow, 38 * LPM, rtol=1e-4)
    np.testing.assert_allclose(slope, flow / (2 * 35 * BAR), rtol=1e-3)  # dQ/dp = Q/(2 dp)
    closed, _ = land_flow(-0.2, 35 * BAR, K, 0.0, TRANSITION)
    assert closed == 0.0
    reverse, _ = land_flow(0.5, -10 * BAR, K, 0.0, TRANSITION)
    assert reverse < 0.0  # the sign follows the drop


def test_leakage_and_the_meter_in_series():
    leak = 0.3 * LPM / math.sqrt(70 * BAR)
    at_null, _ = land_flow(0.0, 70 * BAR, K, leak, TRANSITION)
    np.testing.assert_allclose(at_null, 0.3 * LPM, rtol=1e-4)
    # an orifice of 2 bar at 20 l/min in series takes its share of the drop
    meter = 2 * BAR / (20 * LPM) ** 2
    alone, _ = land_flow(1.0, 10 * BAR, K, 0.0, TRANSITION)
    behind, _ = land_flow(1.0, 10 * BAR, K, 0.0, TRANSITION, meter)
    land_drop = (behind / K) ** 2
    laminar = 1e-3 * math.sqrt(TRANSITION) / K * behind  # the floor keeping the slope finite
    np.testing.assert_allclose(land_drop + meter * behind**2 + laminar, 10 * BAR, rtol=1e-9)
    assert behind < alone


@given(st.floats(0.01, 30.0), st.floats(2.0, 200.0))
def test_the_table_inverse_returns_the_flow(flow_lpm, drop_bar):
    x = opening_for_flow(flow_lpm * LPM, drop_bar * BAR, K, 1 * BAR)
    if x <= 1.0:
        passed, _ = land_flow(x, drop_bar * BAR, K, 0.0, TRANSITION)
        # the laminar floor changes the flow by less than 1e-3 at these drops
        np.testing.assert_allclose(passed, flow_lpm * LPM, rtol=1e-3)


def test_the_inverse_saturates_without_drop():
    assert opening_for_flow(5 * LPM, 0.0, K, 1 * BAR) > opening_for_flow(5 * LPM, 5 * BAR, K, 1 * BAR)


def test_split():
    assert split_flow_demand(2.0) == (0.0, 2.0)
    assert split_flow_demand(-3.0) == (3.0, 0.0)


def test_spool_is_second_order_at_its_natural_frequency():
    """The spool ODE's transfer function is w_n^2/(s^2 + 2 zeta w_n s + w_n^2): -90 deg at w_n
    (K1's 80 Hz), read off the function by finite differences of its linear right-hand side."""
    wn, zeta = 2 * math.pi * 80.0, 0.7
    a_x = spool_acceleration(1.0, 0.0, 0.0, wn, zeta) - spool_acceleration(0.0, 0.0, 0.0, wn, zeta)
    a_v = spool_acceleration(0.0, 1.0, 0.0, wn, zeta) - spool_acceleration(0.0, 0.0, 0.0, wn, zeta)
    b_u = spool_acceleration(0.0, 0.0, 1.0, wn, zeta)
    a, b = np.array([[0.0, 1.0], [a_x, a_v]]), np.array([0.0, b_u])
    response = np.linalg.solve(1j * wn * np.eye(2) - a, b)[0]  # C (jw I - A)^-1 B, C = [1, 0]
    # finite differences of a linear function are exact to rounding: 1e-9 deg, 1e-9 relative
    np.testing.assert_allclose(np.degrees(np.angle(response)), -90.0, atol=1e-9)
    np.testing.assert_allclose(abs(response), 1 / (2 * zeta), rtol=1e-9)


def test_meter_zero_offset_errs_most_at_low_flow():
    """K2: the metered flow's error stays below 1 % of reading at 5 l/min and above, and grows
    beyond it as the flow falls below 5 l/min (18 % at 1 l/min; the rig file's meter: 2 bar
    at 20 l/min, zero error 2 mbar)."""
    k, offset = 20 * LPM / math.sqrt(2 * BAR), 0.002 * BAR

    def error(q):
        return metered_flow(meter_pressure_drop(q, k) + offset, k, 1e-5 * BAR) - q

    # the square root's rounding below 1 Pa changes a 200 Pa reading by (1/200)^2/4 = 6e-6
    np.testing.assert_allclose(error(0.0), k * math.sqrt(offset), rtol=1e-5)
    for q in (5 * LPM, 8 * LPM, 20 * LPM):
        assert abs(error(q)) < 0.01 * q
    flows = np.array([0.5, 1.0, 2.0, 4.0]) * LPM
    relative = np.array([abs(error(q)) / q for q in flows])
    assert np.all(relative > 0.01) and np.all(np.diff(relative) < 0) and relative[1] > 0.15
    # zero-mean sinusoidal flow of 10 l/min amplitude: mean error far below the zero-flow one
    t = np.linspace(0, 1, 2001)[:-1]
    flows = 10 * LPM * np.sin(2 * math.pi * t)
    mean_error = np.mean([error(q) for q in flows])
    assert abs(mean_error) < 0.25 * error(0.0)


@given(st.floats(-30.0, 30.0))
def test_meter_without_offset_reads_true(flow_lpm):
    k = 20 * LPM / math.sqrt(2 * BAR)
    reading = metered_flow(meter_pressure_drop(flow_lpm * LPM, k), k, 1e-9 * BAR)
    # below ~0.001 l/min the drop falls under the 1e-4 Pa rounding of the root: atol 1e-8 m^3/s
    np.testing.assert_allclose(reading, flow_lpm * LPM, rtol=1e-6, atol=1e-8)


def test_line_drop():
    np.testing.assert_allclose(line_pressure_drop(2.0, 3.0, 5.0), 3.0 * 2.0 + 5.0 * 4.0)
    np.testing.assert_allclose(line_pressure_drop(-2.0, 3.0, 5.0), -26.0)
