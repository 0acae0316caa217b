"""The ideal-actuator run (hilqual.sizing.ideal): invariants of the valve, chambers and
environment, and the requirements read off its trace."""

import math

import numpy as np
import pandas as pd
import pytest

from hilqual.errors import InputError
from hilqual.rig.physics import spool_opening
from hilqual.sizing.equations import required_torque_nm
from hilqual.sizing.ideal import (
    IDEAL_COLUMNS,
    flow_rates_m3_s2,
    peak_shaft_torque_nm,
    physical_environment,
    requirements_of,
    simulate_ideal,
)

DT = 1e-3


def cylinder(rig, friction="6000 lbf/normalized", mass="1000 lbf*s/normalized"):
    """Infinite cylinder, 21,600 kg, friction time constant M/k_f ≈ 0.17 s: settles in 3 s."""
    return physical_environment("infinite_cylinder_pressure_to_flow",
                                {"mass": mass, "viscous_friction": friction}, rig)


def extend(n=3000, level=6.8):
    """Neutral for 0.1 s, then flow P→B (cap side): the cylinder extends."""
    command = np.full(n, 6.0)
    command[100:] = level
    return command


@pytest.fixture(scope="module")
def steady(rig):
    env = cylinder(rig)
    return env, simulate_ideal(env, extend(), rig)


def test_trace_columns(steady):
    env, trace = steady
    assert tuple(trace.columns[:len(IDEAL_COLUMNS)]) == IDEAL_COLUMNS
    assert [c[4:] for c in trace.columns[len(IDEAL_COLUMNS):]] == list(env.signal_names)
    np.testing.assert_allclose(np.diff(trace["time_s"]), DT, rtol=1e-9)


def test_actuator_flows_are_piston_velocity_times_areas(rig, steady):
    """Continuity (docs/CONTRACTS.md): rod −A_rod·ẋ, cap +A_cap·ẋ at every step."""
    env, trace = steady
    v = trace["env_velocity_m_s"].to_numpy()
    # k_d·(A·v/k_d): exact up to two roundings
    np.testing.assert_allclose(trace["flow_actuator_a_m3_s"], -env.area_rod_m2 * v,
                               rtol=1e-14, atol=1e-22)
    np.testing.assert_allclose(trace["flow_actuator_b_m3_s"], env.values["area_cap"] * v,
                               rtol=1e-14, atol=1e-22)
    assert v[-1] > 0  # 6.8 V: the cylinder extends


def test_steady_state_chamber_flows_and_force_balance(steady):
    """At terminal velocity the valve feeds each chamber what the piston takes (plus the
    shock valve's leak, which the rig's smoothed relief edge has too), the cap/rod flow
    ratio is the area ratio 1.37 (p. 83), and p_cap·A_cap − p_rod·A_rod = k_f·ẋ."""
    env, trace = steady
    end = trace.iloc[-200:]
    for port in "ab":
        valve, actuator, relief = (end[f"{c}_{port}_m3_s"].to_numpy() for c in
                                   ("flow", "flow_actuator", "flow_relief"))
        # 2 s after the step the transient (τ ≈ 0.17 s) is e^-12 of the flow: 1e-5 relative
        np.testing.assert_allclose(valve, actuator + relief, rtol=1e-5, atol=1e-12)
    ratio = -end["flow_actuator_b_m3_s"] / end["flow_actuator_a_m3_s"]
    np.testing.assert_allclose(ratio, env.values["area_ratio"], rtol=1e-12)
    force = end["pressure_b_pa"] * env.values["area_cap"] - end["pressure_a_pa"] * env.area_rod_m2
    np.testing.assert_allclose(force, env.values["viscous_friction"] * end["env_velocity_m_s"],
                               rtol=1e-5)


def test_meter_in_flow_is_pressure_compensated(rig):
    """The PVB compensator holds the metering drop: the meter-in flow is the nominal flow
    times the spool opening, whatever the load (two frictions, two pressures)."""
    opening = spool_opening(-(0.8 / 3.0), rig["valve.deadband"] / 3.0, rig["valve.opening_exponent"])
    expected = rig["valve.nominal_flow"] * opening  # 25 L/min × 0.12 = 3 L/min
    pressures = []
    for friction in ("3000 lbf/normalized", "12000 lbf/normalized"):
        trace = simulate_ideal(cylinder(rig, friction), extend(), rig)
        end = trace.iloc[-100:]
        # the line loss sits behind the compensator's sensing point: 1e-4 of the flow is the
        # regularised orifice near its 1 bar transition and the relief leak
        np.testing.assert_allclose(end["flow_b_m3_s"], expected, rtol=1e-3)
        pressures.append(end["pressure_b_pa"].mean())
    assert pressures[1] > 2 * pressures[0]  # four times the friction, a different load


def stored_volume_m3(rig, pressure):
    """Oil stored in a hose above gauge zero's reference [m³]: ∫ V/β_eff dp in closed form,
    β_eff = β(1 − e^{−p_abs/p_air}) → (V/β)·p_air·ln(e^{p_abs/p_air} − 1)."""
    air = rig["hose.air_pressure"]
    absolute = np.maximum(pressure + rig["oil.atmospheric_pressure"], rig["oil.vapour_pressure"])
    return rig["hose.volume"] / rig["hose.bulk_modulus"] * air * np.log(np.expm1(absolute / air))


def balance_error_m3(rig, trace):
    """Largest |∫(q_valve − q_actuator − q_relief) dt − Δ(stored volume)| over both ports."""
    errors = []
    for port in "ab":
        net = (trace[f"flow_{port}_m3_s"] - trace[f"flow_actuator_{port}_m3_s"]
               - trace[f"flow_relief_{port}_m3_s"]).to_numpy()
        p = trace[f"pressure_{port}_pa"].to_numpy()
        stored = stored_volume_m3(rig, p[1:]) - stored_volume_m3(rig, p[0])
        errors.append(np.max(np.abs(np.cumsum(net)[:-1] * DT - stored)))
    return max(errors)


def test_oil_volume_is_conserved_to_first_order_in_the_sub_step(rig):
    """Volume balance of both chambers through the start-up transient: the mismatch is
    the first-order error of the implicit Euler sub-steps (it halves with the sub-step),
    and at the rig's 0.25 ms it is below 1e-3 of the oil that passed the actuator."""
    env, command = cylinder(rig), extend()
    errors = {}
    for substep in ("0.5 ms", "0.25 ms", "0.125 ms"):
        trace = simulate_ideal(env, command, rig.with_overrides({"timing.plant_substep": substep}))
        errors[substep] = balance_error_m3(rig, trace)
        if substep == "0.25 ms":
            throughput = trace["flow_actuator_b_m3_s"].abs().sum() * DT
    np.testing.assert_allclose(errors["0.5 ms"] / errors["0.25 ms"], 2.0, rtol=0.1)
    np.testing.assert_allclose(errors["0.25 ms"] / errors["0.125 ms"], 2.0, rtol=0.1)
    assert errors["0.25 ms"] < 1e-3 * throughput


def test_the_boom_holds_at_neutral(rig):
    """Closed valve: the boom starts on its holding pressure and stays put.  The only oil
    leaving the chambers is the leak of the shock valves' smoothed edge (the rig's relief
    model, ~2e-8 m³/s at any pressure); on the air-softened cap side at gauge zero it pulls
    the cap below zero, which takes 2 % off the rod pressure the weight needs in 2 s."""
    env = physical_environment("backhoe_boom", {}, rig)
    trace = simulate_ideal(env, np.full(2000, 6.0), rig)
    holding = env.holding_pressure_rod_pa(env.values["initial_angle"])
    np.testing.assert_allclose(trace["pressure_a_pa"].iloc[0], holding, rtol=1e-15)
    assert trace["flow_a_m3_s"].abs().max() == 0.0 and trace["flow_b_m3_s"].abs().max() == 0.0
    relief = trace[["flow_relief_a_m3_s", "flow_relief_b_m3_s"]].to_numpy()
    assert 0.0 < relief.min() and relief.max() < 3e-8
    np.testing.assert_allclose(trace["pressure_a_pa"], holding, rtol=0.03)
    # the leak's stroke: 2 s × 3e-8 m³/s / A_rod (2.3e-3 m²) / moment arm (0.13 m) = 2e-4 rad
    np.testing.assert_allclose(trace["env_boom_angle_rad"], env.values["initial_angle"], atol=2e-4)
    # the rod pressure follows the cap: p_rod·A_rod − p_cap·A_cap stays the weight's
    difference = (trace["pressure_a_pa"] * env.area_rod_m2
                  - trace["pressure_b_pa"] * env.values["area_cap"])
    np.testing.assert_allclose(difference, holding * env.area_rod_m2, rtol=2e-3)


def test_same_inputs_same_numbers_bit_for_bit(rig, steady):
    env, trace = steady
    again = simulate_ideal(cylinder(rig), extend(), rig)
    pd.testing.assert_frame_equal(trace, again, check_exact=True)


def test_a_flow_to_pressure_cylinder_runs_as_its_physical_twin(rig):
    config = {"mass": "30000 lbf*s/normalized", "differentiator_window": 10,
              "acceleration_filter_cutoff": "1 Hz"}
    env = physical_environment("infinite_cylinder_flow_to_pressure", config, rig)
    twin = physical_environment("infinite_cylinder_pressure_to_flow",
                                {"mass": "30000 lbf*s/normalized"}, rig)
    assert env.name == "infinite_cylinder_pressure_to_flow"
    assert dict(env.values) == dict(twin.values)


def test_bad_environments(rig):
    with pytest.raises(InputError, match="unknown environment") as info:
        physical_environment("trampoline", {}, rig, file="x.toml")
    assert info.value.key == "environment.kind"
    with pytest.raises(InputError, match="mass") as info:
        physical_environment("infinite_cylinder_pressure_to_flow", {"mass": "-1 kg"}, rig)
    from hilqual.environments import make_environment
    inverse = make_environment("infinite_cylinder_flow_to_pressure", {},
                               displacement_m3_rad=rig["gear_motor.displacement"],
                               nominal_speed_rad_s=rig["motor.nominal_speed"])
    with pytest.raises(InputError, match="physical_environment"):
        simulate_ideal(inverse, np.full(10, 6.0), rig)


def synthetic_trace():
    """A trace with known peaks: rod pressure 5 MPa at 0.3 s; cap flow ±2e-4 at 0.6 s; the
    steepest flow change at 0.6 s, cap side, 2e-4/1e-3 = 0.2 m³/s²."""
    n = 1000
    trace = pd.DataFrame({c: np.zeros(n) for c in IDEAL_COLUMNS})
    trace["time_s"] = np.arange(n) * DT
    trace.loc[300, "pressure_a_pa"] = 5e6
    trace.loc[100:200, "pressure_b_pa"] = 1e6
    trace.loc[500:599, "flow_actuator_b_m3_s"] = np.linspace(0.0, -1e-4, 100)
    trace.loc[600:, "flow_actuator_b_m3_s"] = 1e-4
    trace.loc[600:, "flow_actuator_a_m3_s"] = -1e-4 / 1.37
    return trace


def test_requirements_of_a_known_trace():
    found = requirements_of(synthetic_trace())
    assert (found.pressure_max.value, found.pressure_max.port) == (5e6, "a")
    np.testing.assert_allclose(found.pressure_max.time_s, 0.3, atol=1e-12)
    np.testing.assert_allclose(found.flow_max.value, 1e-4, rtol=1e-12)
    assert found.flow_max.port == "b"
    np.testing.assert_allclose(found.flow_rate_max.value, 2e-4 / DT, rtol=1e-9)
    assert found.flow_rate_max.port == "b"
    np.testing.assert_allclose(found.flow_rate_max.time_s, 0.6, atol=1e-12)
    rates = flow_rates_m3_s2(synthetic_trace())
    assert math.isnan(rates["a"][0])  # no backward difference at the first sample


def test_requirements_in_a_window():
    found = requirements_of(synthetic_trace(), window=(0.05, 0.25))
    assert (found.pressure_max.value, found.pressure_max.port) == (1e6, "b")
    assert found.flow_max.value == 0.0
    with pytest.raises(InputError, match="fewer than two samples") as info:
        requirements_of(synthetic_trace(), window=(0.3001, 0.3002))
    assert info.value.key == "--window"


def test_torque_along_a_run_is_within_the_worst_case(rig):
    """B2-like raise of the boom: what the run asks at once is at most ch. VI's sum of the
    maxima (here half of it: the largest pressure and flow change do not coincide), and at
    least the torque that holds the boom at rest at t = 0, k_d·p_rod(0)."""
    env = physical_environment("backhoe_boom", {"initial_angle": "0.3 rad"}, rig)
    command = np.full(5000, 6.0)
    command[1000:4000] = 5.2
    trace = simulate_ideal(env, command, rig)
    found = requirements_of(trace)
    inertia, b, k = 0.012, 5e-4, rig["gear_motor.displacement"]
    peak = peak_shaft_torque_nm(trace, inertia, b, k)
    worst = required_torque_nm(found.pressure_max.value, found.flow_max.value,
                               found.flow_rate_max.value, inertia, b, k)
    assert k * trace["pressure_a_pa"].iloc[0] <= peak.value <= worst
