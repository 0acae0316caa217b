"""The servo-valve rig's behaviour:

- its pressure loop's -90 deg bandwidth on P4's chirp is several times the motor rig's;
- its zero-flow hold (Z3-type) shows the larger steady error below 5 l/min that K2 states;
- an over-running load without the extra supply is reported as not emulated.
"""

import math

import numpy as np
import pytest

from hilqual.adapters import make_adapter
from hilqual.catalogue.loader import load_experiment
from hilqual.errors import InputError
from hilqual.rig import PortSetup, Scenario
from hilqual.servovalve import TRACE_COLUMNS, NotEmulated, simulate
from hilqual.suite.runner import Task, run_experiment, run_task
from hilqual.units import psi_to_pa, ureg

from servovalve_data import DATA, catalogue_file

LPM = ureg.Quantity(1, "L/min").m_as("m^3/s")  # [m^3/s]
#: "several times": at least three
SEVERAL = 3.0


def _metric(rig_spec, prefix_or_file, name, *, seed=0, overrides=None):
    path = prefix_or_file if hasattr(prefix_or_file, "suffix") else catalogue_file(prefix_or_file)
    experiment = load_experiment(path)
    run = run_experiment(experiment, make_adapter(rig_spec, overrides=overrides), seed=seed)
    return run.metrics[name].value, run


def test_trace_columns_and_determinism(servo_rig):
    scenario = Scenario(0.5, port_a=PortSetup("pressure", psi_to_pa(500.0)),
                        port_b=PortSetup("speed", 0.0), valve_command=4.7)
    first, again = simulate(servo_rig, scenario, seed=3), simulate(servo_rig, scenario, seed=3)
    assert tuple(first.columns) == TRACE_COLUMNS
    np.testing.assert_array_equal(first.to_numpy(), again.to_numpy())  # bit for bit
    other = simulate(servo_rig, scenario, seed=4)
    assert not np.array_equal(first["pressure_a_pa"], other["pressure_a_pa"])
    assert not any(c.startswith(("speed", "torque")) for c in first.columns)
    assert np.all(np.isnan(first["ref_flow_a_m3_s"])) and np.all(np.isnan(first["ref_pressure_b_pa"]))


def test_a_speed_reference_is_a_flow(servo_rig):
    """A speed port absorbs the flow k_d w a bench motor would.  The valve under test meters
    about 10 l/min into port A (4.5 V) and the rig absorbs 10 l/min through its flow table,
    which errs by its null-leakage error only (0.1 l/min per land at 70 bar: < 2 % here)."""
    k_d = servo_rig["gear_motor.displacement"]
    flow = 10 * LPM
    scenario = Scenario(2.0, port_a=PortSetup("speed", flow / k_d, initial_pressure=psi_to_pa(1000.0)),
                        port_b=PortSetup("speed", 0.0), valve_command=4.5)
    trace = simulate(servo_rig, scenario, seed=0)
    settled = (trace["time_s"] > 0.5).to_numpy()
    np.testing.assert_allclose(trace["ref_flow_a_m3_s"][settled], flow, rtol=1e-12)
    np.testing.assert_allclose(trace["flow_demand_a_m3_s"][settled], flow, rtol=1e-12)
    np.testing.assert_allclose(trace["flow_servo_a_m3_s"][settled].mean(), flow, rtol=0.02)


def test_substep_convergence(servo_rig):
    """Halving the plant sub-step moves the P4-type pressure trace by < 0.5 % RMS."""
    chirp = psi_to_pa(300.0) + psi_to_pa(50.0) * np.sin(2 * math.pi * 10.0 * np.arange(1500) * 1e-3)
    scenario = Scenario(1.5, port_a=PortSetup("pressure", chirp), port_b=PortSetup("speed", 0.0),
                        valve_command=4.7)
    fine = servo_rig.with_overrides({"numerics.plant_substep": "0.0625 ms"})
    a = simulate(servo_rig, scenario, seed=0)["pressure_true_a_pa"].to_numpy()
    b = simulate(fine, scenario, seed=0)["pressure_true_a_pa"].to_numpy()
    assert np.sqrt(np.mean((a - b) ** 2)) < 0.005 * np.sqrt(np.mean(b**2))


def test_ports_it_cannot_have(servo_rig):
    with pytest.raises(InputError, match="open-loop torque needs a motor"):
        simulate(servo_rig, Scenario(0.1, port_a=PortSetup("torque", 1.0)))
    # a catalogue [bench] experiment (Fig. 12) is not emulated here, not a bad input
    with pytest.raises(NotEmulated, match="calibration bench of thesis Fig. 12"):
        simulate(servo_rig, Scenario(0.1, bench_flow_a=1e-4))


def test_p4_pressure_bandwidth_is_several_times_the_motor_rigs():
    """Must-show: P4's chirp (0.5-30 Hz about 300 psi, 2.1 GPM): the servo rig's -90 deg
    bandwidth against the motor rig's (~4.8 Hz), both measured here."""
    servo, _ = _metric("servo-valve-ramden", "P4", "bandwidth_90deg_hz")
    motor, _ = _metric("gatech-2005", "P4", "bandwidth_90deg_hz")
    assert 3.0 < motor < 7.0  # the motor rig as the thesis has it (6 Hz) and the twin (4.8)
    assert servo >= SEVERAL * motor, (servo, motor)
    zero_flow, _ = _metric("servo-valve-ramden", "Z1", "bandwidth_90deg_hz")
    assert zero_flow > servo  # without the valve under test's flow in the loop it is faster


def test_zero_flow_hold_has_the_larger_steady_error_k2_states():
    """Must-show (K2, 'pressure errors occur at low flows (less than 5 l/min) in steady
    state'): the servo rig holding pressure at zero flow errs by more than Q1's 5 % and by
    several times its own error at 2.1 GPM (8 l/min, P5), where the motor rig's zero-flow
    hold stays near Q1's 5 %."""
    zero_flow = DATA / "Z3-steady-error.toml"
    servo_zero, _ = _metric("servo-valve-ramden", zero_flow, "steady_state_error_pct")
    servo_flow, _ = _metric("servo-valve-ramden", "P5", "steady_state_error_pct")
    motor_zero, _ = _metric("gatech-2005", zero_flow, "steady_state_error_pct")
    assert servo_zero > 5.0 and servo_zero > SEVERAL * servo_flow, (servo_zero, servo_flow)
    assert servo_zero > SEVERAL * motor_zero, (servo_zero, motor_zero)
    # the error is an offset (steady), not a limit cycle: the hold passes H1
    _, run = _metric("servo-valve-ramden", zero_flow, "steady_state_error_psi")
    assert run.health.passed


def test_over_running_load_without_extra_supply_is_not_emulated(tmp_path):
    """Must-show: B1 lowers the boom (the load over-runs: the rod side holds it and must be
    fed against the PVG's meter-out).  With the extra supply the rig emulates it; without, the
    run is an error naming why, and no trace is written."""
    experiment = load_experiment(catalogue_file("B1"))
    fitted = make_adapter("servo-valve-ramden")
    run_experiment(experiment, fitted, seed=0)  # no error
    bare = make_adapter("servo-valve-ramden", overrides={"servo_supply.extra_supply": "0"})
    with pytest.raises(NotEmulated, match=r"not emulated by servo-valve-ramden: port A .*"
                                          r"needs the extra supply"):
        run_experiment(experiment, bare, seed=0)
    trace = tmp_path / "B1.csv"
    task = Task("B1-boom-lowering", str(catalogue_file("B1")), 0, {}, {}, "servo-valve-ramden",
                {"servo_supply.extra_supply": "0"}, 0, str(trace))
    result = run_task(task)
    assert result.error.startswith("simulation error: not emulated")
    assert "extra_supply = 0" in result.error and not trace.exists() and not result.metrics


def test_a_resistive_load_needs_no_extra_supply():
    """The light cylinder of C4 only resists the valve's flow: emulated on the charge supply."""
    value, run = _metric("servo-valve-ramden", "C4", "pressure_spike_rod_psi",
                         overrides={"servo_supply.extra_supply": "0"})
    assert math.isfinite(value)
