"""The FMU adapter against FMUs with known answers (tests/adapters/fmu_models.py)."""

import json
import math
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fmu_models import PRESSURE, SPEED, analytic_bandwidth_hz, analytic_settling_time_s
from hilqual.adapters import FmuAdapter, RigAdapter, rig_view
from hilqual.environments.dispatch import MAX_SIGNALS, environment_step, make_environment_on_rig
from hilqual.qualify.measure import measure
from hilqual.rig import PortSetup, Scenario
from hilqual.catalogue.scenario import build_scenario

DT = 1e-3  # [s] controller and communication step (thesis p. 57)


@pytest.fixture(scope="module")
def adapter(fmu2):
    """The FMI 2.0 FMU in this process (FMI 3.0: see test_fmi3_known_answers)."""
    return FmuAdapter(fmu2)


@pytest.fixture(scope="module")
def runs(adapter, experiment):
    """S1, S3 and P4 against the FMU, measured as the catalogue measures them."""
    out = {}
    for experiment_id in ("S1-speed-chirp", "S3-speed-step", "P4-pressure-chirp-flow"):
        spec = experiment(experiment_id)
        trace = adapter.run(experiment_id, build_scenario(spec, adapter.parameters), seed=0)
        out[experiment_id] = (trace, measure(spec, trace, rig_view(adapter)))
    return out


def test_fmi3_known_answers(fmu3, experiment):
    """The same known answers from the FMI 3.0 FMU, in its own process (fmu_subprocess.py)."""
    script = Path(__file__).with_name("fmu_subprocess.py")
    done = subprocess.run([sys.executable, str(script), str(fmu3), "S1-speed-chirp", "S3-speed-step",
                           "P4-pressure-chirp-flow"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout)
    assert result["describe"]["fmi_version"] == "3.0"
    runs = result["runs"]
    np.testing.assert_allclose(runs["S1-speed-chirp"]["metrics"]["bandwidth_90deg_hz"],
                               analytic_bandwidth_hz(SPEED, DT), rtol=0.03)
    np.testing.assert_allclose(runs["P4-pressure-chirp-flow"]["metrics"]["bandwidth_90deg_hz"],
                               analytic_bandwidth_hz(PRESSURE, DT), rtol=0.03)
    step = runs["S3-speed-step"]["metrics"]
    np.testing.assert_allclose(step["settling_time_s"], analytic_settling_time_s(SPEED, 0.05), atol=DT)
    np.testing.assert_allclose(step["delay_s"], SPEED.delay_s + DT, atol=0.5 * DT)
    assert runs["S3-speed-step"]["columns"][0] == "time_s"
    assert runs["S3-speed-step"]["samples"] == round(experiment("S3-speed-step").duration / DT)


def test_is_a_rig_adapter(adapter):
    assert isinstance(adapter, RigAdapter)
    assert adapter.kind == "fmu"
    info = adapter.describe()
    assert info["fmi_version"] == adapter.rig.fmi_version
    assert len(info["sha256"]) == 64
    assert adapter.sensor_full_scale() == {}


def test_speed_chirp_bandwidth(runs):
    # within 3 % of the analytic -90 deg frequency of the sampled system
    # (c2d(G, zoh) * z^-d: the response the harness sees at its 1 kHz samples)
    measured = runs["S1-speed-chirp"][1]["bandwidth_90deg_hz"].value
    np.testing.assert_allclose(measured, analytic_bandwidth_hz(SPEED, DT), rtol=0.03)


def test_pressure_chirp_bandwidth(runs):
    measured = runs["P4-pressure-chirp-flow"][1]["bandwidth_90deg_hz"].value
    np.testing.assert_allclose(measured, analytic_bandwidth_hz(PRESSURE, DT), rtol=0.03)
    # above the -90 deg frequency a second order falls at -40 dB/decade
    slope = runs["P4-pressure-chirp-flow"][1]["magnitude_slope_db_per_decade"].value
    np.testing.assert_allclose(slope, -40.0, atol=5.0)


def test_speed_step_settling_and_delay(runs):
    metrics = runs["S3-speed-step"][1]
    # settling (band 5 %, the experiment's) within one sample: the step is sampled at 1 kHz
    np.testing.assert_allclose(metrics["settling_time_s"].value,
                               analytic_settling_time_s(SPEED, 0.05), atol=DT)
    # first change one step after the pure delay: the input set at t reaches the output
    # read at t + dt (zero-order hold of co-simulation); within one sample of the delay
    delay = metrics["delay_s"].value
    assert abs(delay - SPEED.delay_s) <= DT + 1e-9
    np.testing.assert_allclose(delay, SPEED.delay_s + DT, atol=0.5 * DT)


def test_effort_is_measured(runs):
    share = runs["S1-speed-chirp"][1]["torque_share_at_bandwidth_pct"]
    assert math.isfinite(share.value) and share.value > 0


def test_trace_columns(runs, experiment):
    trace = runs["S3-speed-step"][0]
    assert trace.columns[0] == "time_s"
    np.testing.assert_allclose(np.diff(trace["time_s"]), DT, rtol=1e-9)
    assert len(trace) == round(experiment("S3-speed-step").duration / DT)  # 1 kHz
    # the harness writes what it set: speed port A -> ref_speed, ref_pressure NaN
    assert np.isnan(trace["ref_pressure_a_pa"]).all()
    np.testing.assert_allclose(trace["ref_speed_a_rad_s"].iloc[-1], -0.1 * 3000 * 2 * math.pi / 60)
    np.testing.assert_allclose(trace["valve_cmd_v"], 9.0)
    # columns the FMU does not provide are absent, not NaN
    for absent in ("pressure_true_a_pa", "flow_a_m3_s", "supply_pressure_pa", "oil_temp_c"):
        assert absent not in trace.columns
    assert trace.attrs["fmu_not_applied"] == ["supply_on = 0"]


def test_deterministic(adapter, experiment):
    spec = experiment("S3-speed-step")
    first = adapter.run("S3", build_scenario(spec, adapter.parameters), seed=3)
    second = adapter.run("S3", build_scenario(spec, adapter.parameters), seed=3)
    np.testing.assert_array_equal(first.to_numpy(), second.to_numpy())  # bit for bit


def test_environment_runs_on_the_harness_side(adapter, rig):
    """The references the harness set are the environment's outputs for the measured
    signals it read: replaying the trace's measured columns through the same step gives
    the trace's references exactly."""
    env = make_environment_on_rig("backhoe_boom", None, rig)
    scenario = Scenario(1.0, port_a=PortSetup("environment"), port_b=PortSetup("environment"),
                        valve_command=6.0, environment=env)
    trace = adapter.run("boom", scenario, seed=0)
    assert {f"env_{name}" for name in env.signal_names} <= set(trace.columns)
    state = np.asarray(env.initial_state(), float).copy()
    out, measured = np.zeros(MAX_SIGNALS), np.zeros(5)
    columns = ["pressure_a_pa", "pressure_b_pa", "speed_meas_a_rad_s", "speed_meas_b_rad_s", "valve_cmd_v"]
    refs = np.empty((len(trace), 2))
    for k, row in enumerate(trace[columns].to_numpy()):
        measured[:] = row
        environment_step(env.kind, np.asarray(env.params_array(), float), state, measured, out, DT)
        refs[k] = out[:2]
    np.testing.assert_array_equal(refs[:, 0], trace["ref_speed_a_rad_s"])
    np.testing.assert_array_equal(refs[:, 1], trace["ref_speed_b_rad_s"])
    # the boom starts held by the pressures the FMU began with, then moves
    # (the weight is held on the rod side, port A: docs/ENVIRONMENTS.md)
    held = env.initial_port_pressures()[0]
    assert held > 1e6
    np.testing.assert_allclose(trace["pressure_a_pa"].iloc[0], held, rtol=1e-12)
    assert np.ptp(trace["ref_speed_b_rad_s"]) > 0


def test_missing_outputs_are_absent(fmu_speed_only, experiment):
    adapter = FmuAdapter(fmu_speed_only)
    spec = experiment("S3-speed-step")
    trace = adapter.run("S3", build_scenario(spec, adapter.parameters), seed=0)
    assert "pressure_a_pa" not in trace.columns and "speed_meas_a_rad_s" in trace.columns


def test_environment_needs_the_measured_outputs(fmu_speed_only, rig):
    from hilqual.adapters import FmuError

    env = make_environment_on_rig("infinite_cylinder_pressure_to_flow", None, rig)
    scenario = Scenario(0.1, port_a=PortSetup("environment"), port_b=PortSetup("environment"),
                        environment=env)
    with pytest.raises(FmuError, match="pressure_a_pa, pressure_b_pa.*does not provide"):
        FmuAdapter(fmu_speed_only).run("C3", scenario, seed=0)


def test_bench_flow_is_refused(fmu2):
    from hilqual.adapters import FmuError

    scenario = Scenario(0.1, port_a=PortSetup("pressure", 1e6), bench_flow_a=1e-4)
    with pytest.raises(FmuError, match="bench flow"):
        FmuAdapter(fmu2).run("X", scenario, seed=0)


def test_pickles_for_worker_processes(fmu2):
    adapter = FmuAdapter(fmu2)
    copy = pickle.loads(pickle.dumps(adapter))
    scenario = Scenario(0.05, port_a=PortSetup("speed", 10.0))
    np.testing.assert_array_equal(adapter.run("x", scenario, 0).to_numpy(),
                                  copy.run("x", scenario, 0).to_numpy())


def test_absent_column_is_not_provided(fmu_speed_only, experiment):
    """P4 against an FMU without pressure outputs: its metrics say so, nothing crashes."""
    adapter = FmuAdapter(fmu_speed_only)
    spec = experiment("P4-pressure-chirp-flow")
    trace = adapter.run("P4", build_scenario(spec, adapter.parameters), seed=0)
    view = rig_view(adapter)
    assert "pressure_a_pa" not in view.provided and "speed_meas_a_rad_s" in view.provided
    bandwidth = measure(spec, trace, view)["bandwidth_90deg_hz"]
    assert math.isnan(bandwidth.value) and "not provided by this rig" in bandwidth.reason
