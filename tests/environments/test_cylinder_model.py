"""Model-alone tests of the infinite cylinder in both causalities (thesis Figs. 41–50)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hilqual.environments import make_environment
from hilqual.environments.cylinder import (
    cylinder_force,
    desired_rod_pressure,
    flow_to_pressure_step,
    lowpass_first_order,
    motor_speed_cap,
    motor_speed_rod,
    pressure_to_flow_step,
    velocity_update,
    window_derivative,
)

K_D = 0.58 * 0.0254**3 / (2 * math.pi)  # 0.58 in³/rev gear motor [m³/rad]
OMEGA_NOM = 3000 * 2 * math.pi / 60  # normalized speed 1.0 [rad/s]
DT = 1e-3


def build(name, **overrides):
    return make_environment(name, overrides, displacement_m3_rad=K_D, nominal_speed_rad_s=OMEGA_NOM)


def run(env, measured_rows):
    """Step ``env`` over rows of measured signals; return the ``out`` rows."""
    params, state = env.params_array(), env.initial_state()
    outs = np.zeros((len(measured_rows), env.out_length))
    for k, measured in enumerate(measured_rows):
        env.step(params, state, np.asarray(measured, dtype=float), outs[k], DT)
    return outs


# ------------------------------------------------------------------ physics functions

def test_motor_speeds_follow_the_contract_signs():
    area_rod, area_cap = 2.0e-3, 2.74e-3
    extending = 0.05
    assert motor_speed_rod(extending, area_rod, K_D) < 0  # rod motor pumps oil to the valve
    assert motor_speed_cap(extending, area_cap, K_D) > 0  # cap motor absorbs oil
    ratio = motor_speed_cap(extending, area_cap, K_D) / motor_speed_rod(extending, area_rod, K_D)
    np.testing.assert_allclose(ratio, -1.37, rtol=1e-12)


def test_cylinder_force_is_cap_push_minus_rod_pull():
    np.testing.assert_allclose(cylinder_force(2e6, 1e6, 2e-3, 3e-3), 1e6 * 3e-3 - 2e6 * 2e-3)


def test_window_derivative_exact_on_a_ramp():
    slope = 3.7  # [m/s²]; exact to rounding: a ramp has no higher derivative
    np.testing.assert_allclose(window_derivative(slope * 0.25, slope * 0.24, 10, DT), slope, rtol=1e-12)


def test_lowpass_unity_dc_gain_and_half_power_at_cutoff():
    # prewarped bilinear transform: |H| = 1/sqrt(2) exactly at f_c, 1 at DC
    cutoff = 20.0
    c = math.tan(math.pi * cutoff * DT)
    z = np.exp(1j * 2 * math.pi * cutoff * DT)
    gain = abs(c * (1 + 1 / z) / ((c + 1) + (c - 1) / z))
    np.testing.assert_allclose(gain, 1 / math.sqrt(2), rtol=1e-12)
    y, u_prev = 0.0, 0.0
    for _ in range(2000):
        y, u_prev = lowpass_first_order(1.0, u_prev, y, cutoff, DT), 1.0
    np.testing.assert_allclose(y, 1.0, rtol=1e-12)
    assert lowpass_first_order(5.0, 0.0, 0.0, 0.0, DT) == 5.0  # 0 Hz: filter off


def test_velocity_update_exact_with_friction_of_either_sign():
    mass, dt = 1000.0, 1e-3
    for friction in (5e4, -5e4):  # -: negative virtual friction (C5) grows exactly
        v = 0.1
        for _ in range(500):
            v = velocity_update(v, 0.0, mass, friction, dt)
        np.testing.assert_allclose(v, 0.1 * math.exp(-friction / mass * 0.5), rtol=1e-10)


def test_velocity_update_reaches_terminal_velocity():
    v = 0.0
    for _ in range(20000):
        v = velocity_update(v, 300.0, 500.0, 1e4, DT)
    np.testing.assert_allclose(v, 300.0 / 1e4, rtol=1e-9)


# ------------------------------------------------------------------ pressure-to-flow

def test_constant_pressures_give_exact_acceleration_and_work_equals_kinetic_energy():
    env = build("infinite_cylinder_pressure_to_flow", viscous_friction="0 N*s/m")
    v = env.values
    p_rod, p_cap = 2.0e6, 1.0e6
    force = p_cap * v["area_cap"] - p_rod * env.area_rod_m2
    n = 800
    outs = run(env, [[p_rod, p_cap, 0.0, 0.0, 6.0]] * n)
    acceleration = force / v["mass"]
    np.testing.assert_allclose(outs[:, 4], acceleration, rtol=1e-9)
    t = DT * n
    np.testing.assert_allclose(outs[-1, 2], acceleration * t, rtol=1e-12)
    np.testing.assert_allclose(outs[-1, 3], 0.5 * acceleration * t**2, rtol=1e-12)
    kinetic = 0.5 * v["mass"] * outs[-1, 2] ** 2
    np.testing.assert_allclose(kinetic, force * outs[-1, 3], rtol=1e-12)  # work-energy


def test_energy_conserved_with_closed_hoses_and_no_friction():
    """No valve flow, no friction: the mass oscillates on the oil columns of two closed hoses
    that the test integrates (ideal linear compliance, motors tracking exactly).  Kinetic energy
    plus the energy stored by the pressure deviations from the (balanced) preload is conserved.
    The loop is symplectic Euler (model: v from p[k]; test: p from v[k+1]), whose energy error
    is bounded, oscillating with amplitude ≈ ω·dt/2 ≈ 1.5 % at this 4.7 Hz: tolerance 2 %,
    and no drift between the first and the last oscillation beyond 0.1 %."""
    env = build("infinite_cylinder_pressure_to_flow", viscous_friction="0 N*s/m",
                initial_velocity="0.05 m/s")
    params, state = env.params_array(), env.initial_state()
    mass, area_rod, area_cap = env.values["mass"], env.area_rod_m2, env.values["area_cap"]
    bulk, volume_a, volume_b = 1.0e9, 1.0e-3, 1.5e-3
    preload = np.array([3.0e6, 3.0e6 * area_rod / area_cap])  # in force balance
    p = preload.copy()
    out = np.zeros(env.out_length)

    def energy(velocity):
        deviation = p - preload
        stored = (volume_a * deviation[0] ** 2 + volume_b * deviation[1] ** 2) / (2 * bulk)
        return 0.5 * mass * velocity**2 + stored

    e0 = energy(env.values["initial_velocity"])
    energies, rod_pressures = [], []
    for _ in range(3000):  # 14 oscillations
        pressure_to_flow_step(params, state, np.array([p[0], p[1], 0.0, 0.0, 6.0]), out, DT)
        # hose continuity with no valve flow: dp/dt = -β/V · k_d·ω
        p[0] += DT * -bulk / volume_a * K_D * out[0]
        p[1] += DT * -bulk / volume_b * K_D * out[1]
        energies.append(energy(out[2]))
        rod_pressures.append(p[0])
    energies = np.array(energies)
    assert np.ptp(rod_pressures) > 1e5  # it did oscillate: the rod pressure swung > 1 bar
    np.testing.assert_allclose(energies, e0, rtol=2e-2)
    period = int(round(2 * math.pi / math.sqrt(bulk * (area_rod**2 / volume_a
                                                       + area_cap**2 / volume_b) / mass) / DT))
    np.testing.assert_allclose(energies[-period:].mean(), energies[:period].mean(), rtol=1e-3)


def test_rod_pressure_retracts_and_motor_speeds_oppose_by_area_ratio():
    env = build("infinite_cylinder_pressure_to_flow")
    outs = run(env, [[3.0e6, 0.0, 0.0, 0.0, 5.2]] * 50)
    assert outs[-1, 2] < 0  # retraction (valve flow into the rod side)
    assert outs[-1, 0] > 0 and outs[-1, 1] < 0  # rod motor absorbs, cap motor pumps
    np.testing.assert_allclose(outs[-1, 1] / outs[-1, 0], -1.37, rtol=1e-12)
    np.testing.assert_allclose(outs[:, 5:7], outs[:, 0:2])  # signals repeat the references


def test_friction_signal_uses_converted_friction():
    env = build("infinite_cylinder_pressure_to_flow", initial_velocity="0.1 m/s")
    out = run(env, [[0.0, 0.0, 0.0, 0.0, 6.0]])[0]
    np.testing.assert_allclose(out[8], env.values["viscous_friction"] * 0.1, rtol=1e-12)


# ------------------------------------------------------------------ flow-to-pressure

def test_flow_to_pressure_differentiator_exact_on_velocity_ramp():
    env = build("infinite_cylinder_flow_to_pressure", acceleration_filter_cutoff="0 Hz")
    acceleration = -0.8  # [m/s²]
    n = 40
    velocity = acceleration * DT * np.arange(1, n + 1)
    omega_rod = -env.area_rod_m2 * velocity / K_D  # the rod motor that this velocity turns
    outs = run(env, [[0.0, 0.0, w, 0.0, 6.0] for w in omega_rod])
    # from the 10th sample on the window holds the ramp only (before: the initial rest value)
    np.testing.assert_allclose(outs[9:, 4], acceleration, rtol=1e-9)
    np.testing.assert_allclose(outs[9:, 3], acceleration, rtol=1e-9)


def test_flow_to_pressure_filtered_acceleration_converges_on_ramp():
    env = build("infinite_cylinder_flow_to_pressure", acceleration_filter_cutoff="20 Hz")  # τ = 8 ms
    acceleration = 0.5
    n = 400  # 50 time constants
    velocity = acceleration * DT * np.arange(1, n + 1)
    outs = run(env, [[0.0, 0.0, -env.area_rod_m2 * v / K_D, 0.0, 6.0] for v in velocity])
    np.testing.assert_allclose(outs[-1, 3], acceleration, rtol=1e-9)
    assert abs(outs[12, 3] - acceleration) > 0.05 * acceleration  # the filter lags at first


def test_flow_to_pressure_constant_speed_force_balance_and_continuity():
    env = build("infinite_cylinder_flow_to_pressure")
    v = env.values
    omega_rod = 100.0  # valve flow into the rod side: retraction
    p_cap = 1.5e6
    outs = run(env, [[0.0, p_cap, omega_rod, 0.0, 5.2]] * 5000)  # 30 time constants of 1 Hz
    velocity = -K_D * omega_rod / env.area_rod_m2
    np.testing.assert_allclose(outs[-1, 2], velocity, rtol=1e-12)
    expected = (p_cap * v["area_cap"] - v["viscous_friction"] * velocity) / env.area_rod_m2
    np.testing.assert_allclose(outs[-1, 0], expected, rtol=1e-9)
    np.testing.assert_allclose(outs[-1, 1], -1.37 * omega_rod, rtol=1e-12)  # cap pumps 1.37×


def test_flow_to_pressure_desired_pressure_clamped_at_vapour_floor():
    env = build("infinite_cylinder_flow_to_pressure", acceleration_filter_cutoff="0 Hz")
    outs = run(env, [[0.0, 0.0, 0.0, 0.0, 6.0], [0.0, 0.0, -500.0, 0.0, 6.0]])
    np.testing.assert_allclose(outs[1, 0], -0.98e5, rtol=1e-12)  # strong extension demand


def test_the_two_causalities_are_inverse_models():
    """Drive pressure-to-flow with known pressures, feed its rod speed to flow-to-pressure
    (1-sample window, no filter, no friction): the desired rod pressure is the applied one."""
    forward = build("infinite_cylinder_pressure_to_flow", viscous_friction="0 N*s/m")
    inverse = build("infinite_cylinder_flow_to_pressure", viscous_friction="0 N*s/m",
                    differentiator_window=1, acceleration_filter_cutoff="0 Hz")
    fp, fs, ip, ist = (forward.params_array(), forward.initial_state(),
                       inverse.params_array(), inverse.initial_state())
    fo, io = np.zeros(forward.out_length), np.zeros(inverse.out_length)
    for k in range(200):
        p_rod, p_cap = 2e6 + 5e5 * math.sin(0.05 * k), 1.2e6
        pressure_to_flow_step(fp, fs, np.array([p_rod, p_cap, 0, 0, 6.0]), fo, DT)
        flow_to_pressure_step(ip, ist, np.array([0.0, p_cap, fo[0], 0, 6.0]), io, DT)
        np.testing.assert_allclose(io[0], p_rod, rtol=1e-6)


@pytest.mark.parametrize("mass", [453.6, 13607.8, 31751.5])
def test_desired_rod_pressure_scales_with_mass(mass):
    base = desired_rod_pressure(0.0, 0.0, 1e6, mass, 2e-3, 2.74e-3, 0.0)
    np.testing.assert_allclose(desired_rod_pressure(-1.0, 0.0, 1e6, mass, 2e-3, 2.74e-3, 0.0) - base,
                               mass / 2e-3, rtol=1e-12)


@given(st.floats(-3e7, 3e7), st.floats(-3e7, 3e7), st.sampled_from(
    ["infinite_cylinder_pressure_to_flow", "backhoe_boom"]))
@settings(max_examples=40, deadline=None)
def test_speed_references_always_oppose_by_the_area_ratio(pressure_rod, pressure_cap, name):
    """Continuity (p. 68): whatever the pressures, ω_B = −1.37·ω_A (both SPEED mode)."""
    env = build(name)
    out = run(env, [[pressure_rod, pressure_cap, 0.0, 0.0, 6.0]] * 3)[-1]
    np.testing.assert_allclose(out[1], -1.37 * out[0], rtol=1e-12, atol=1e-12)
