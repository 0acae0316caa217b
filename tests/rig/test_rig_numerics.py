"""Numerical honesty and determinism of the engine."""

import math

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from hilqual.rig import PortSetup, Scenario, calibrated_tables, simulate
from hilqual.rig.plant import NAUX, NJ, NU, NX, U_BENCH_A, U_BENCH_B, U_MOOG, U_TQ_A, U_TQ_B, U_VALVE, initial_state, plant_params, plant_rhs
from hilqual.rig.sensors import pressure_noise
from hilqual.rig.scenario import _supply_equilibrium

from hilqual.units import psi_to_pa

PSI = psi_to_pa(1.0)  # [Pa]


def speed_step_scenario(rig, duration=2.0):
    n = int(round(duration * 1000))
    ref = np.zeros(n)
    ref[500:] = -0.1 * rig["motor.nominal_speed"]
    ref[1300:] = -0.05 * rig["motor.nominal_speed"]
    return Scenario(duration, port_a=PortSetup("speed", ref), valve_command=9.0, supply="regulated")


def relative_rms(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2)))


def test_halving_the_substep_changes_the_trace_by_less_than_0_1_percent(rig):
    """Convergence: the rig's sub-step (1 ms) against 0.125 ms sub-steps, the same tables (no
    recalibration)."""
    tables = calibrated_tables(rig)
    scenario = speed_step_scenario(rig)
    coarse = simulate(rig, scenario, tables=tables)
    fine = simulate(rig.with_overrides({"timing.plant_substep": "0.125 ms"}), scenario, tables=tables)
    assert relative_rms(coarse["speed_a_rad_s"].to_numpy(), fine["speed_a_rad_s"].to_numpy()) < 1e-3


def test_the_rigs_substep_halved_changes_the_trace_by_less_than_0_1_percent(rig):
    """Convergence by halving the rig's own sub-step (1 ms -> 0.5 ms), on the same run."""
    tables = calibrated_tables(rig)
    scenario = speed_step_scenario(rig)
    coarse = simulate(rig, scenario, tables=tables)
    half = 0.5 * rig["timing.plant_substep"]
    fine = simulate(rig.with_overrides({"timing.plant_substep": f"{half} s"}), scenario, tables=tables)
    assert relative_rms(coarse["speed_a_rad_s"].to_numpy(), fine["speed_a_rad_s"].to_numpy()) < 1e-3


def test_engine_agrees_with_solve_ivp(rig):
    """The same plant equations, integrated by scipy's Radau at rtol 1e-8 with the engine's
    zero-order-held inputs (amplifier torques, valve and Moog commands), agree within 0.5 %
    RMS on a 2 s speed-step run.  The plant state starts where the engine's did."""
    scenario = speed_step_scenario(rig)
    trace = simulate(rig, scenario)
    P = plant_params(rig)
    x = initial_state(rig)
    _supply_equilibrium(rig, x, rig["supply.flow_reference"])
    dx, jac, aux = np.zeros(NX), np.zeros(NJ), np.zeros(NAUX)
    u = np.zeros(NU)
    u[U_BENCH_A] = u[U_BENCH_B] = math.nan

    def rhs(_t, y):
        plant_rhs(y, u, P, dx, jac, aux)
        return dx.copy()

    speeds = np.empty(len(trace))
    inputs = trace[["torque_amp_a_nm", "torque_amp_b_nm", "valve_cmd_v", "moog_cmd"]].to_numpy()
    for k in range(len(trace)):
        speeds[k] = x[0]
        u[U_TQ_A], u[U_TQ_B], u[U_VALVE], u[U_MOOG] = inputs[k]
        x = solve_ivp(rhs, (0.0, 1e-3), x, method="Radau", rtol=1e-8, atol=1e-9).y[:, -1]
    assert relative_rms(trace["speed_a_rad_s"].to_numpy(), speeds) < 5e-3


def test_same_seed_gives_bit_identical_traces(rig):
    scenario = Scenario(1.0, port_a=PortSetup("pressure", 400 * PSI, initial_pressure=400 * PSI), valve_command=4.7)
    first = simulate(rig, scenario, seed=7)
    second = simulate(rig, scenario, seed=7)
    pd.testing.assert_frame_equal(first, second, check_exact=True)


def test_another_seed_changes_only_the_noise(rig):
    """Open loop (torque commands, no feedback of the noisy pressures): the physical states are
    bit-identical across seeds, the pressure read-outs differ by the sensor noise."""
    scenario = Scenario(1.0, port_a=PortSetup("torque", 6.0, initial_pressure=500 * PSI), valve_command=4.7, supply="off")
    a = simulate(rig, scenario, seed=1)
    b = simulate(rig, scenario, seed=2)
    for column in ("speed_a_rad_s", "pressure_hose_a_pa", "pressure_true_a_pa", "flow_a_m3_s", "spool_pos"):
        np.testing.assert_array_equal(a[column], b[column])
    difference = (a["pressure_a_pa"] - b["pressure_a_pa"]).std()
    noise = pressure_noise(rig, 1000, 1e-3, 1)[0].std()
    assert 0.8 * np.sqrt(2) * noise < difference < 1.2 * np.sqrt(2) * noise


def test_trace_frame_holds_the_environments_columns_as_inserting_them_one_by_one_would(rig):
    """The environment's signals join the engine's columns in one block: the same frame
    (names, order, values, dtypes, attrs) and each column laid out in memory as a column
    inserted alone is (contiguous), the engine's own still views of its output array."""
    from hilqual.rig.engine import MAX_SIGNALS, TRACE_COLUMNS
    from hilqual.rig.scenario import trace_frame

    class Environment:
        signal_names = ("position_m", "velocity_m_s", "force_n")

    rng = np.random.default_rng(5)
    out = rng.standard_normal((700, len(TRACE_COLUMNS)))
    env_out = rng.standard_normal((700, MAX_SIGNALS))
    got = trace_frame(out, env_out, Environment(), rig, 3)
    expected = pd.DataFrame(out, columns=list(TRACE_COLUMNS), copy=False)
    for j, name in enumerate(Environment.signal_names):
        expected[f"env_{name}"] = env_out[:, 2 + j]
    expected.attrs.update({"rig": rig.name, "rig_sha256": rig.sha256, "seed": 3})
    assert got.equals(expected) and list(got.columns) == list(expected.columns)
    assert got.attrs == expected.attrs
    for column in got.columns:
        a, b = got[column].to_numpy(), expected[column].to_numpy()
        assert a.strides == b.strides and np.shares_memory(a, out) == np.shares_memory(b, out)
    assert list(trace_frame(out, env_out, None, rig, 3).columns) == list(TRACE_COLUMNS)


def test_a_rig_without_read_out_noise_reads_what_its_zero_noise_would_give(rig, monkeypatch):
    """The quiet rig (H1's re-run) draws no noise: its trace is, to the bit (signs of zero
    included), the one its drawn noise of zero amplitude gives; a noisy rig still draws."""
    from hilqual.rig import scenario
    from hilqual.rig.twin import quiet_rig

    quiet, tables = quiet_rig(rig), calibrated_tables(rig)
    run = speed_step_scenario(quiet, duration=1.0)
    got = scenario.run_scenario(quiet, run, tables=tables, seed=4)
    drawn = []

    def drawing(rig_, n, dt, seed):
        drawn.append(seed)
        return np.ascontiguousarray(pressure_noise(rig_, n, dt, seed).T)

    monkeypatch.setattr(scenario, "_read_out_noise", drawing)
    expected = scenario.run_scenario(quiet, run, tables=tables, seed=4)
    assert drawn == [4]
    assert got.to_numpy().tobytes() == expected.to_numpy().tobytes()
    monkeypatch.undo()
    assert not np.any(scenario._read_out_noise(quiet, 50, 1e-3, 4))
    assert np.all(scenario._read_out_noise(rig, 50, 1e-3, 4) == pressure_noise(rig, 50, 1e-3, 4).T)
