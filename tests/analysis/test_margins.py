"""Loop margins: python-control's margins agree with the closed loop's own eigenvalues."""

import math

import numpy as np
import pytest
from analysis_helpers import catalogue_scenario

from hilqual.analysis import model_at, operating_point
from hilqual.analysis.linearize import OperatingPoint
from hilqual.analysis.margins import (
    _growth,
    closed_with_gain,
    loop_margins,
    margins_of,
    stable_gain_range,
)
from hilqual.rig.scenario import loop_with


@pytest.fixture(scope="module")
def s1_point(rig):
    _, scenario = catalogue_scenario("S1", rig)
    return operating_point(rig, scenario, 1.9)


@pytest.fixture(scope="module")
def p4_point(rig):
    _, scenario = catalogue_scenario("P4", rig)
    return operating_point(rig, scenario, 1.9)


def test_closing_the_opened_loop_gives_the_closed_loops_eigenvalues(s1_point):
    """u = y on the opened speed loop reproduces the closed loop's period map (rtol 1e-6:
    both are central differences of the same compiled step)."""
    closed = np.linalg.eigvals(model_at(s1_point).scaled_a)
    opened = model_at(s1_point, ("a",))
    reclosed = np.linalg.eigvals(closed_with_gain(opened, "a", 1.0))
    big = lambda z: np.sort_complex(z[np.abs(z) > 1e-3])  # noqa: E731 - the deadbeat delay lines aside
    np.testing.assert_allclose(big(reclosed), big(closed), rtol=1e-6, atol=1e-9)


def test_gain_margin_is_where_the_closed_loop_reaches_the_unit_circle(rig, s1_point):
    """Scaling the speed PID's three gains by the gain margin puts a closed-loop pole on the
    unit circle at the phase-crossover frequency (the loop gain is linear in kp, ki, kd at a
    frozen operating point): |z| within 1e-3 of 1, frequency within 2 %."""
    margins = margins_of(model_at(s1_point, ("a",)), "a", "speed_a")
    assert margins.gain_margin > 1.5
    gm = margins.gain_margin
    scaled = rig.with_overrides({f"speed_controller.{k}": f"{rig[f'speed_controller.{k}'] * gm!r} {unit}"
                                 for k, unit in (("kp", "N*m*s/rad"), ("ki", "N*m/rad"), ("kd", "N*m*s^2/rad"))})
    loop = loop_with(s1_point.loop, scaled)
    model = model_at(OperatingPoint(s1_point.prepared._replace(loop=loop), s1_point.k0, s1_point.state))
    np.testing.assert_allclose(_growth(model.scaled_a, model.state_names), 1.0, atol=1e-3)
    values = np.linalg.eigvals(model.scaled_a)
    rim = values[np.argmin(np.abs(np.abs(values) - 1.0) + (np.abs(values.imag) < 1e-9))]
    frequency = abs(np.angle(rim)) / (2 * math.pi * model.period_s)
    np.testing.assert_allclose(frequency, margins.phase_crossover_hz, rtol=0.02)


def test_python_control_gain_margin_agrees_with_the_eigenvalue_scan(s1_point, p4_point):
    """The torque loop (exact at the tick) and the flow loop (the response at the input's own
    frequency, aliases left out): python-control's gain margin and the upper end of the
    stable gain range found from eigenvalues agree within 0.2 dB."""
    speed = margins_of(model_at(s1_point, ("a",)), "a")
    flow = margins_of(model_at(p4_point, ("flow",)), "flow")
    for m in (speed, flow):
        np.testing.assert_allclose(m.gain_margin_db, 20 * math.log10(m.stable_gain[1]), atol=0.2)


def test_delay_margin_is_phase_margin_over_crossover(s1_point):
    m = loop_margins(s1_point)["speed_a"]
    np.testing.assert_allclose(m.delay_margin_s, math.radians(m.phase_margin_deg) / (2 * math.pi * m.crossover_hz),
                               rtol=1e-9)


def test_a_stuck_shaft_has_no_loop_gain(s1_point):
    """S1's port B holds zero speed stuck in the Karnopp band: its torque moves nothing, no
    crossover (python-control: an infinite margin), stable for any gain scanned."""
    m = loop_margins(s1_point)["speed_b"]
    assert math.isnan(m.crossover_hz) and not math.isfinite(m.phase_margin_deg)
    assert m.stable_gain == (0.01, 100.0)


def test_beyond_the_stable_gain_range_the_loop_grows(s1_point):
    opened = model_at(s1_point, ("a",))
    low, high = stable_gain_range(opened, "a")
    assert low < 1.0 < high
    assert _growth(closed_with_gain(opened, "a", high * 1.05), opened.state_names) > 1.0
