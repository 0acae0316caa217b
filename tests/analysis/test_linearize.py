"""The linearisation of the compiled step: known answers on a linear rig, and invariants."""

import cmath
import importlib
import math

import numpy as np
import pytest
from analysis_helpers import analytic_motor_hose_poles, catalogue_scenario, linear_scenario

from hilqual.analysis import linearize, model_at, operating_point
from hilqual.analysis.linearize import operating_points
from hilqual.analysis.modes import modes, motor_hose_mode
from hilqual.errors import InputError
from hilqual.rig.integrator import ROS_GAMMA

linearize_module = importlib.import_module("hilqual.analysis.linearize")  # (the package exports the function)
AT_S = 0.3  # [s] operating time on the linear rig (any: its Jacobian does not depend on it)


@pytest.fixture(scope="module")
def linear_model(linear_rig, linear_tables):
    return linearize(linear_rig, linear_scenario(linear_rig), at=AT_S, tables=linear_tables)


def test_motor_hose_poles_match_the_analytic_second_order_model(linear_rig, linear_model):
    """Within 1 % of |s|: the engine's symplectic step of the shaft-hose coupling keeps the
    pair's energy, so only the frequency moves, by about (omega h)^2 / 24 (3e-6 at 6 Hz and
    h = 1 ms); the next test checks the map itself."""
    mode = motor_hose_mode(modes(linear_model)[0], "a")
    expected = analytic_motor_hose_poles(linear_rig)[0]
    expected = expected if expected.imag > 0 else expected.conjugate()
    assert abs(mode.s - expected) / abs(expected) < 0.01
    np.testing.assert_allclose(mode.frequency_hz, abs(expected.imag) / (2 * math.pi), rtol=0.01)


def test_period_map_equals_the_integrators_own_map(linear_rig, linear_model):
    """The Jacobian is the engine's discrete map itself: per sub-step the shaft-hose block's
    Rosenbrock step ``y += (I - g hK)^-2 (I - g^2 hK) h A y`` (hilqual.rig.plant.
    _motor_hose_step: K the block's couplings and the hose's diagonal, A the whole linear
    right-hand side, the viscous term explicit), over the 4 ms period's sub-steps.  Central
    differences of a linear map are exact up to rounding: rtol 1e-6."""
    j = linear_rig["motor.rotor_inertia"] + linear_rig["motor.coupling_inertia"] + linear_rig["gear_motor.inertia"]
    kd, b = linear_rig["gear_motor.displacement"], linear_rig["gear_motor.viscous_friction"]
    cap = linear_rig["hose.volume"] / linear_rig["hose.bulk_modulus"]
    c = linear_rig["gear_motor.leakage_coefficient"]
    h = linear_rig["timing.plant_substep"]
    a = np.array([[-b / j, kd / j], [-kd / cap, -c / cap]])  # (w, p)
    k = np.array([[0.0, kd / j], [-kd / cap, -c / cap]])
    g = ROS_GAMMA
    w = np.linalg.inv(np.eye(2) - g * h * k)
    sub = np.eye(2) + w @ w @ (np.eye(2) - g * g * h * k) @ (h * a)
    steps = round(linear_model.period_s / h)
    expected = np.linalg.eigvals(np.linalg.matrix_power(sub, steps))
    expected = expected[np.argmax(expected.imag)]
    mode = motor_hose_mode(modes(linear_model)[0], "a")
    np.testing.assert_allclose([mode.z.real, mode.z.imag], [expected.real, expected.imag], rtol=1e-6)


def test_a_stuck_shaft_has_no_motor_hose_mode(rig):
    """S1: port B holds zero speed at valve 9 V (its hose open to tank): the Karnopp stick
    holds the shaft, its speed relaxes in 1 ms and no mode couples its speed and pressure."""
    _, scenario = catalogue_scenario("S1", rig)
    model = linearize(rig, scenario, at=1.9)
    assert model.stuck == (False, True)
    assert motor_hose_mode(modes(model)[0], "b") is None


def test_the_model_does_not_depend_on_the_finite_difference_step(rig, monkeypatch):
    """P3 at its 300 psi hold: steps of 1e-4 and 1e-5 of each scale give the same motor-hose
    eigenvalue within 1e-4 (the step is far from both rounding and the nonlinearity)."""
    _, scenario = catalogue_scenario("P3", rig)
    op = operating_point(rig, scenario, 3.4)
    coarse = motor_hose_mode(modes(model_at(op))[0], "a").z
    monkeypatch.setattr(linearize_module, "DELTA", 1e-5)
    fine = motor_hose_mode(modes(model_at(op))[0], "a").z
    assert abs(coarse - fine) / abs(fine) < 1e-4


def test_linearising_leaves_the_operating_point_untouched(rig):
    _, scenario = catalogue_scenario("S1", rig)
    op = operating_point(rig, scenario, 1.5)
    before = [np.array(a, copy=True) for a in op.state]
    model_at(op, ("a",))
    for a, b in zip(before, op.state):
        np.testing.assert_array_equal(a, b)


def test_operating_points_of_one_run_equal_separate_runs(rig):
    """Snapshots of one run at several ticks are bit-identical to a run to each tick."""
    _, scenario = catalogue_scenario("Z2", rig)
    joint = operating_points(rig, scenario, [1.2, 0.5, 1.9])
    for point in joint:
        alone = operating_point(rig, scenario, point.at_s)
        assert alone.k0 == point.k0
        for a, b in zip(alone.state, point.state):
            np.testing.assert_array_equal(a, b)


def test_the_operating_point_is_the_amplifier_tick_at_or_before_the_time(rig):
    _, scenario = catalogue_scenario("S1", rig)
    op = operating_point(rig, scenario, 1.2375)
    assert op.k0 == 1236 and op.k0 % op.period_steps == 0


def test_period_map_eigenvalues_do_not_depend_on_the_starting_phase_on_a_linear_rig(linear_rig, linear_tables):
    """The map over one period from a tick and the map from the next tick have the same
    eigenvalues (Floquet multipliers): compared on the linear rig, whose map is constant."""
    scenario = linear_scenario(linear_rig)
    first = motor_hose_mode(modes(linearize(linear_rig, scenario, at=AT_S, tables=linear_tables))[0], "a").z
    later = motor_hose_mode(modes(linearize(linear_rig, scenario, at=AT_S + 0.004, tables=linear_tables))[0], "a").z
    assert abs(first - later) < 1e-9


def test_the_lifted_state_space_reproduces_the_model(linear_model):
    sys = linear_model.state_space()
    assert sys.dt == pytest.approx(linear_model.period_s)
    assert sys.ninputs == linear_model.steps * len(linear_model.input_names)
    np.testing.assert_array_equal(sys.A, linear_model.a)


def test_frequency_response_at_low_frequency_is_the_static_gain(linear_rig, linear_tables):
    """At 0.05 Hz the pressure follows a torque step of 1 N*m by 1/k_d (the motor holds the
    pressure at k_d p = tau; leakage changes it by b c / k_d^2 = 3.5e-5 of it)."""
    model = linearize(linear_rig, linear_scenario(linear_rig), at=AT_S, tables=linear_tables)
    response = model.frequency_response("ref_a", "pressure_hose_a_pa", [0.05])[0]
    np.testing.assert_allclose(abs(response), 1.0 / linear_rig["gear_motor.displacement"], rtol=1e-3)
    assert abs(cmath.phase(response)) < math.radians(5.0)


@pytest.mark.parametrize("at", [0.0, -1.0, 5.0, math.nan])
def test_a_time_outside_the_run_is_an_input_error(linear_rig, linear_tables, at):
    with pytest.raises(InputError, match="at"):
        linearize(linear_rig, linear_scenario(linear_rig), at=at, tables=linear_tables)


def test_an_unknown_loop_is_an_input_error(linear_rig, linear_tables):
    op = operating_point(linear_rig, linear_scenario(linear_rig), AT_S, tables=linear_tables)
    with pytest.raises(InputError, match="unknown loop"):
        model_at(op, ("pressure",))
