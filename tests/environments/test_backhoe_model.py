"""Model-alone tests of the backhoe boom (thesis Figs. 51–56, 60; R12, R13)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hilqual.environments import make_environment
from hilqual.units import PSI_PA as PSI_TO_PA, STANDARD_GRAVITY_M_S2
from hilqual.environments.backhoe import (
    apply_end_stops,
    backhoe_boom_step,
    boom_velocity_update,
    cylinder_friction_force,
    cylinder_friction_slope,
    cylinder_length,
    cylinder_length_rate,
    gravity_torque,
    moment_arm,
)

K_D = 0.58 * 0.0254**3 / (2 * math.pi)  # 0.58 in³/rev gear motor [m³/rad]
OMEGA_NOM = 3000 * 2 * math.pi / 60
DT = 1e-3
ANGLE, BOOM_VELOCITY, CYL_VELOCITY, FLAG = 2, 3, 4, 13  # out indices


def build(**overrides):
    return make_environment("backhoe_boom", overrides, displacement_m3_rad=K_D,
                            nominal_speed_rad_s=OMEGA_NOM)


def geometry(env):
    v = env.values
    return v["base_mount_x"], v["base_mount_y"], v["rod_eye_along"], v["rod_eye_normal"]


def run(env, pressure_rod, pressure_cap, steps, state=None):
    params = env.params_array()
    state = env.initial_state() if state is None else state
    outs = np.zeros((steps, env.out_length))
    measured = np.array([pressure_rod, pressure_cap, 0.0, 0.0, 6.0])
    for k in range(steps):
        backhoe_boom_step(params, state, measured, outs[k], DT)
    return outs, state


# ------------------------------------------------------------------ geometry (Fig. 55, R13)

@pytest.mark.parametrize("angle, expected", [(0.2, 0.2), (1.2, 0.1)])
def test_moment_arm_matches_fig_55_within_10_percent(angle, expected):
    # "boom torque is 20 % of cylinder force" at 0.2 rad, 10 % at 1.2 rad: arm 0.2 m / 0.1 m
    np.testing.assert_allclose(moment_arm(angle, *geometry(build())), expected, rtol=0.10)


def test_length_rate_is_the_derivative_of_length():
    g = geometry(build())
    h = 1e-6  # central difference: error ~h² ≈ 1e-12 m/rad
    for angle in np.linspace(0.2, 1.3, 12):
        numeric = (cylinder_length(angle + h, *g) - cylinder_length(angle - h, *g)) / (2 * h)
        np.testing.assert_allclose(cylinder_length_rate(angle, *g), numeric, rtol=1e-7)


def test_extension_lowers_the_boom_over_the_whole_range():
    env = build()
    rates = [cylinder_length_rate(a, *geometry(env)) for a in np.linspace(0.2, 1.3, 50)]
    assert max(rates) < 0  # dL/dθ < 0: cylinder longer ⇔ boom lower (p. 80)


def test_torque_from_force_by_virtual_work():
    """τ·δθ = F·δL: a pulling (negative) cylinder force raises the boom."""
    env = build()
    g, angle, force = geometry(env), 0.6, -1.0e4
    h = 1e-6
    work = force * (cylinder_length(angle + h, *g) - cylinder_length(angle, *g))
    np.testing.assert_allclose(force * cylinder_length_rate(angle, *g) * h, work, rtol=1e-5)
    assert force * cylinder_length_rate(angle, *g) > 0


# ------------------------------------------------------------------ gravity and holding

def test_gravity_torque_lowers_and_is_largest_near_horizontal():
    torques = [gravity_torque(a, 220.0, 1.0, 0.0, STANDARD_GRAVITY_M_S2) for a in (0.0, 0.7, 1.2)]
    np.testing.assert_allclose(torques[0], -220.0 * STANDARD_GRAVITY_M_S2, rtol=1e-12)
    assert torques[0] < torques[1] < torques[2] < 0


@pytest.mark.parametrize("angle", [0.25, 0.5, 0.9, 1.2])
def test_holding_still_needs_gravity_torque_over_moment_arm(angle):
    env = build(initial_angle=f"{angle} rad")
    v = env.values
    torque = v["boom_mass"] * STANDARD_GRAVITY_M_S2 * v["cg_distance"] * math.cos(angle)
    expected = torque / moment_arm(angle, *geometry(env)) / env.area_rod_m2
    np.testing.assert_allclose(env.holding_pressure_rod_pa(angle), expected, rtol=1e-12)
    outs, state = run(env, expected, 0.0, 2000)
    # balanced to rounding: over 2 s the boom may not move by more than 1 µrad
    np.testing.assert_allclose(state[0], angle, atol=1e-6)
    np.testing.assert_allclose(outs[:, [0, 1]], 0.0, atol=1e-6)
    outs, state = run(env, 0.95 * expected, 0.0, 100)  # 5 % less: the boom sinks
    assert state[0] < angle - 1e-4


def test_holding_pressures_in_the_real_backhoe_range():
    """Fig. 57/58: the real backhoe's pressures stay below 1500 psi; the rod side holds more
    as the boom goes down (Fig. 54, B1) and less as it rises (Fig. 56, B2)."""
    env = build()
    angles = np.linspace(0.2, 1.2, 11)
    pressures = np.array([env.holding_pressure_rod_pa(a) for a in angles]) / PSI_TO_PA
    assert pressures.max() < 1500.0
    assert np.all(np.diff(pressures) < 0)
    np.testing.assert_allclose(pressures[[0, -1]], [667.4, 488.6], rtol=1e-3)  # as documented


# ------------------------------------------------------------------ signs, stops, friction

def test_rod_flow_raises_the_boom_and_motor_speeds_oppose_by_area_ratio():
    env = build()
    holding = env.holding_pressure_rod_pa(0.7)
    outs, state = run(env, 1.3 * holding, 0.0, 100)
    assert state[1] > 0  # boom raises
    assert outs[-1, CYL_VELOCITY] < 0  # cylinder retracts
    assert outs[-1, 0] > 0 and outs[-1, 1] < 0  # rod motor absorbs oil, cap motor pumps it
    np.testing.assert_allclose(outs[-1, 1] / outs[-1, 0], -1.37, rtol=1e-12)
    outs, state = run(env, 0.0, 1.0e5, 100)  # no rod pressure: the boom lowers, cylinder extends
    assert state[1] < 0 and outs[-1, CYL_VELOCITY] > 0 and outs[-1, 0] < 0 < outs[-1, 1]


def test_end_stops_hold_the_angle_within_limits():
    env = build(inertia="100 kg*m^2")
    v = env.values
    outs, _ = run(env, 0.0, 0.0, 3000)  # free fall onto the lower stop
    assert outs[:, ANGLE].min() >= v["angle_min"]
    np.testing.assert_allclose(outs[-1, [ANGLE, BOOM_VELOCITY, FLAG]], [v["angle_min"], 0.0, -1.0])
    np.testing.assert_allclose(outs[-1, [0, 1]], 0.0)  # stopped cylinder: no motor speed
    outs, _ = run(env, 12e6, 0.0, 3000)  # strong raise onto the upper stop
    assert outs[:, ANGLE].max() <= v["angle_max"]
    np.testing.assert_allclose(outs[-1, [ANGLE, BOOM_VELOCITY, FLAG]], [v["angle_max"], 0.0, 1.0])


def test_end_stop_releases_when_the_torque_reverses():
    angle, velocity, flag = apply_end_stops(0.19, -0.3, 0.2, 1.3)
    assert (angle, velocity, flag) == (0.2, 0.0, -1.0)
    assert apply_end_stops(0.2, 0.1, 0.2, 1.3)[1] == 0.1  # moving away from the stop is free
    assert apply_end_stops(0.7, -0.3, 0.2, 1.3) == (0.7, -0.3, 0.0)


def test_friction_is_odd_smooth_and_grows_with_rod_pressure():
    args = (300.0, 30e-6, 2.0e4, 5e-3)  # F_c [N], c_p [N/Pa], b_v [N·s/m], v_s [m/s]
    assert cylinder_friction_force(0.0, 5e6, *args) == 0.0
    np.testing.assert_allclose(cylinder_friction_force(-0.02, 5e6, *args),
                               -cylinder_friction_force(0.02, 5e6, *args))
    assert cylinder_friction_force(0.02, 5e6, *args) > cylinder_friction_force(0.02, 1e6, *args)
    # well above v_s: Coulomb + pressure term + viscous (Fig. 60)
    np.testing.assert_allclose(cylinder_friction_force(0.1, 5e6, *args),
                               300.0 + 30e-6 * 5e6 + 2.0e4 * 0.1, rtol=1e-9)
    # negative (below-gauge) rod pressure does not lower the Coulomb level
    np.testing.assert_allclose(cylinder_friction_force(0.1, -0.9e5, *args), 300.0 + 2.0e3, rtol=1e-9)
    h = 1e-8
    for velocity in (0.0, 0.003, -0.01):
        numeric = (cylinder_friction_force(velocity + h, 2e6, *args)
                   - cylinder_friction_force(velocity - h, 2e6, *args)) / (2 * h)
        np.testing.assert_allclose(cylinder_friction_slope(velocity, 2e6, *args), numeric, rtol=1e-5)


def test_implicit_friction_stable_with_stiff_smoothing():
    """J = 100 kg·m² with a friction slope of 1e6 N·s/m near zero velocity: explicit Euler
    would flip the sign of θ̇ every step (dt·c/J ≫ 2); the implicit update brings the boom to
    rest without a sign change.  (The smooth tanh friction has no true stiction, so a tiny
    creep of µrad/s remains: the holding pressure was set for the start angle.)"""
    env = build(inertia="100 kg*m^2", coulomb_friction="5000 N", friction_smoothing_velocity="5 mm/s")
    state = env.initial_state()
    state[1] = 0.05
    holding = env.holding_pressure_rod_pa(0.7)
    outs, _ = run(env, holding, 0.0, 300, state=state)
    velocity = outs[:, BOOM_VELOCITY]
    assert np.all(velocity > 0)  # no overshoot through zero, no step-to-step flipping
    assert np.all(np.diff(velocity[:20]) < 0) and np.abs(velocity[100:]).max() < 1e-4
    # friction torque -c·θ̇ with dt·c/J = 10: explicit Euler gives 1 - 10 = -9 rad/s
    np.testing.assert_allclose(boom_velocity_update(1.0, -1e6, 100.0, 1e6, DT), 1 / 11, rtol=1e-12)


def test_free_fall_acceleration_without_friction():
    env = build(coulomb_friction="0 N", pressure_friction="0 N/MPa", viscous_friction="0 N*s/m")
    outs, _ = run(env, 0.0, 0.0, 1)
    v = env.values
    expected = -v["boom_mass"] * STANDARD_GRAVITY_M_S2 * v["cg_distance"] * math.cos(0.7) / v["inertia"]
    np.testing.assert_allclose(outs[0, BOOM_VELOCITY], expected * DT, rtol=1e-12)


def oscillation_frequency(env, bulk, volume, steps=3000):
    """Boom on two closed, ideal hoses (no valve flow, motors tracking exactly) integrated by
    the test; returns (measured frequency from zero crossings [Hz], linear prediction [Hz])."""
    params, state = env.params_array(), env.initial_state()
    angle = state[0]
    state[1] = 0.01  # small kick [rad/s]
    area_rod, area_cap = env.area_rod_m2, env.values["area_cap"]
    p = np.array([env.holding_pressure_rod_pa(angle), 0.0])
    out, velocity = np.zeros(env.out_length), []
    for _ in range(steps):
        backhoe_boom_step(params, state, np.array([p[0], p[1], 0.0, 0.0, 6.0]), out, DT)
        p += DT * -bulk / volume * K_D * out[:2]  # hose continuity: dp/dt = -β/V·k_d·ω
        velocity.append(out[BOOM_VELOCITY])
    crossings = np.flatnonzero(np.diff(np.sign(velocity)) != 0)
    measured = (len(crossings) - 1) / (2 * DT * (crossings[-1] - crossings[0]))
    arm = moment_arm(angle, *geometry(env))
    stiffness = arm**2 * bulk * (area_rod**2 + area_cap**2) / volume  # oil columns [N·m/rad]
    return measured, math.sqrt(stiffness / env.values["inertia"]) / (2 * math.pi)


def test_boom_on_ideal_oil_columns_rings_at_its_linear_frequency():
    """Model-alone analogue of B6: no friction, closed hoses of the rig file's size
    (1.2e-4 m³, β = 0.9e9 Pa).  The frequency is √(r²β(A_rod² + A_cap²)/V / J)/2π (gravity
    and geometric stiffness are < 0.1 % of the oil's here, symplectic-Euler error ~(ωdt)²/24):
    within 2 %, and it rises as J falls (1000 → 250 → 100 kg·m²)."""
    frequencies = []
    for inertia in ("1000 kg*m^2", "250 kg*m^2", "100 kg*m^2"):
        env = build(inertia=inertia, coulomb_friction="0 N", pressure_friction="0 N/MPa",
                    viscous_friction="0 N*s/m")
        measured, predicted = oscillation_frequency(env, 0.9e9, 1.2e-4)
        np.testing.assert_allclose(measured, predicted, rtol=0.02)
        frequencies.append(measured)
    assert frequencies[0] < frequencies[1] < frequencies[2]


# ------------------------------------------------------------------ raising: which side holds

def steady_raising_rod_pressure(env, angle, boom_velocity, pressure_cap):
    """Rod pressure [Pa] at which the boom, raising at ``boom_velocity`` [rad/s] through
    ``angle`` [rad] against ``pressure_cap`` [Pa], neither speeds up nor slows down over one
    step of the model (bisection: the boom accelerates monotonically with rod pressure)."""
    params = env.params_array()
    measured = np.array([0.0, pressure_cap, 0.0, 0.0, 6.0])
    out = np.zeros(env.out_length)

    def gain(pressure_rod):
        state = np.array([angle, boom_velocity])
        measured[0] = pressure_rod
        backhoe_boom_step(params, state, measured, out, DT)
        return state[1] - boom_velocity

    low, high = 0.0, 1.0e9
    assert gain(low) < 0 < gain(high)
    for _ in range(80):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if gain(middle) < 0 else (low, middle)
    return 0.5 * (low + high)


@settings(max_examples=60, deadline=None)
@given(angle=st.floats(0.25, 1.2), boom_velocity=st.floats(0.01, 0.5),
       pressure_cap_psi=st.floats(0.0, 1500.0))
def test_steady_raising_needs_rod_pressure_above_cap_pressure(angle, boom_velocity,
                                                              pressure_cap_psi):
    """B2, p. 83.  Raising retracts the cylinder (extension lowers the boom): the boom's
    weight pulls on the rod side, and friction opposes the retraction, so holding a steady
    raise takes p_rod·A_rod = p_cap·A_cap + |F_gravity| + |F_friction|, i.e. p_rod > 1.37·p_cap
    whatever the cap back-pressure through the meter-out orifice.  The thesis's 'pressure
    in the cap side is much higher during raising' can only mean higher than while
    lowering (Fig. 54: near zero), which B2/B3 show; cap above rod in steady raising, as
    the B2 row's summary in figures.toml reads it, contradicts this balance."""
    env = build()
    pressure_cap = pressure_cap_psi * PSI_TO_PA
    pressure_rod = steady_raising_rod_pressure(env, angle, boom_velocity, pressure_cap)
    assert pressure_rod > 1.37 * pressure_cap
    # and at least the holding pressure of that angle on top of the cap's push
    assert pressure_rod >= env.holding_pressure_rod_pa(angle) + 1.37 * pressure_cap - 1.0
