"""The servo-valve rig behind the rig boundary: make_adapter picks it from its rig file, the
catalogue runs on it unchanged, motor columns are "not provided", --set reaches its values."""

import json
import math

import numpy as np
import pytest

from hilqual.adapters import RigAdapter, make_adapter, rig_view
from hilqual.adapters.servovalve import ServoValveAdapter
from hilqual.catalogue.loader import load_experiment
from hilqual.cli import main
from hilqual.errors import RigFileError
from hilqual.suite.runner import run_experiment
from hilqual.units import psi_to_pa

from servovalve_data import RIG_FILE, catalogue_file


def test_make_adapter_picks_the_servo_rig():
    adapter = make_adapter("servo-valve-ramden")
    assert isinstance(adapter, ServoValveAdapter) and isinstance(adapter, RigAdapter)
    assert adapter.kind == "servo_valve"
    assert make_adapter(str(RIG_FILE)).rig.sha256 == adapter.rig.sha256
    info = adapter.describe()
    assert info["name"] == "servo-valve-ramden" and len(info["sha256"]) == 64
    assert info["bench"].endswith("gatech-2005.toml")
    changed = make_adapter("servo-valve-ramden", overrides={"servo_supply.extra_supply": "0"})
    assert not changed.rig.extra_supply and changed.describe()["sha256"] == info["sha256"]
    with pytest.raises(RigFileError, match="unknown servo-valve rig parameter"):
        make_adapter("servo-valve-ramden", overrides={"servo_valve.bandwidth": "80 Hz"})


def test_the_view_says_what_this_rig_has():
    view = rig_view(make_adapter("servo-valve-ramden"))
    assert view.torque_limit is None and view.rig is None
    assert set(view.full_scale) == {"pressure_a_pa", "pressure_b_pa"}
    np.testing.assert_allclose(view.full_scale["pressure_a_pa"][0], psi_to_pa(3000.0))
    assert "flow_servo_a_m3_s" in view.provided and "speed_meas_a_rad_s" not in view.provided
    assert view.speed_full_scale is None


def test_motor_metrics_are_not_provided_and_the_rest_is_measured():
    """C3 on the servo rig: its pressure metrics measured, the torque noise and the motors'
    speed tracking NaN with the reason (as an FMU without those outputs)."""
    run = run_experiment(load_experiment(catalogue_file("C3")),
                         make_adapter("servo-valve-ramden"), seed=0)
    assert math.isfinite(run.metrics["pressure_spike_rod_psi"].value)
    tracking = run.metrics["speed_tracking_nrmse_worse_motor_pct"]
    assert math.isnan(tracking.value) and "not provided by this rig" in tracking.reason
    noise = run.metrics["torque_noise_share_pct"]
    assert math.isnan(noise.value) and "torque" in noise.reason
    assert set(run.trace.columns) >= {"env_velocity_m_s", "flow_meas_a_m3_s", "ref_flow_b_m3_s"}


def test_the_catalogue_runs_unchanged_with_rig(tmp_path, capsys):
    """``hilqual run ID --rig servo-valve-ramden``: results.json names the adapter; --set
    reaches a servo value with the ``rig.`` prefix."""
    out = tmp_path / "run"
    code = main(["run", "P4-pressure-chirp-flow", "Z2-pressure-steps-zero-flow", "--rig",
                 "servo-valve-ramden", "--seed", "0", "--out", str(out), "--no-report",
                 "--set", "rig.servo_valve.damping=0.6"])
    assert code in (0, 1)
    document = json.loads((out / "results.json").read_text())
    assert document["rig"]["adapter"] == "servo_valve"
    assert document["rig"]["name"] == "servo-valve-ramden"
    assert document["rig"]["overrides"] == {"servo_valve.damping": 0.6}
    (p4,) = [e for e in document["experiments"] if e["id"].startswith("P4")]
    assert p4["metrics"]["bandwidth_90deg_hz"]["per_seed"][0] > 10.0
    keys = {c["key"] for c in document["citations"]}
    assert {"Ramden1998", "Thayer1965"} <= keys
    assert (out / "traces" / "P4-pressure-chirp-flow.parquet").is_file()


def test_the_servo_valve_rig_runs_quiet():
    """H1's quiet re-run: the bench's sensor noise and quantisation and the flow meters'
    noise off, every other value the rig's own."""
    adapter = make_adapter("servo-valve-ramden")
    quiet = adapter.quiet()
    assert adapter.runs_quiet and quiet.runs_quiet
    assert quiet.rig["flow_meter.noise"] == 0.0 and quiet.rig["sensors.pressure_noise"] == 0.0
    assert quiet.rig["servo_valve.natural_frequency"] == adapter.rig["servo_valve.natural_frequency"]
    assert 0 < quiet.rig["sensors.adc_resolution"] < adapter.rig["sensors.adc_resolution"]
