"""The boundary itself: the twin adapter, make_adapter's dispatch, the command profile."""

import math

import numpy as np
import pytest

from hilqual.adapters import (
    FmuAdapter,
    RecordedAdapter,
    RigAdapter,
    TwinAdapter,
    column_unit,
    command_profile,
    make_adapter,
)
from hilqual.environments.dispatch import make_environment_on_rig
from hilqual.errors import InputError
from hilqual.rig import PortSetup, Scenario, simulate
from hilqual.rig.scenario import nominal_tables
from hilqual.units import psi_to_pa

DT = 1e-3  # [s]


def test_twin_is_the_simulated_rig(rig):
    tables = nominal_tables(rig)  # no calibration run needed for the comparison
    adapter = TwinAdapter(rig, tables)
    assert isinstance(adapter, RigAdapter) and adapter.kind == "twin"
    scenario = Scenario(0.05, port_a=PortSetup("speed", 10.0), valve_command=9.0)
    np.testing.assert_array_equal(adapter.run("x", scenario, 4).to_numpy(),
                                  simulate(rig, scenario, seed=4, tables=tables).to_numpy())
    full = adapter.sensor_full_scale()
    assert set(full) == {"pressure_a_pa", "pressure_b_pa", "supply_pressure_pa", "pressure_upstream_pa"}
    np.testing.assert_allclose(list(full.values()), psi_to_pa(3000.0))  # thesis p. 33
    info = adapter.describe()
    assert info["name"] == "gatech-2005" and len(info["sha256"]) == 64


def test_make_adapter_twin(rig):
    assert make_adapter(None).parameters.sha256 == rig.sha256
    assert make_adapter("gatech-2005").kind == "twin"
    changed = make_adapter("gatech-2005", overrides={"amplifier.torque_limit": "9.75 N*m"})
    np.testing.assert_allclose(changed.parameters["amplifier.torque_limit"], 9.75)


def test_make_adapter_others(fmu2, tmp_path):
    assert isinstance(make_adapter(str(fmu2)), FmuAdapter)
    (tmp_path / "S3-speed-step.csv").write_text("time_s\n0\n0.001\n")
    assert isinstance(make_adapter(f"traces:{tmp_path}"), RecordedAdapter)
    for spec in (str(fmu2), f"traces:{tmp_path}"):
        with pytest.raises(InputError, match="change a simulated rig only"):
            make_adapter(spec, overrides={"amplifier.torque_limit": "9 N*m"})
    with pytest.raises(InputError, match="no such rig file"):
        make_adapter(str(tmp_path / "absent.toml"))


def test_profile_of_an_environment_scenario(rig):
    env = make_environment_on_rig("infinite_cylinder_flow_to_pressure", None, rig)
    scenario = Scenario(0.01, port_a=PortSetup("environment"), port_b=PortSetup("environment"),
                        valve_command=np.linspace(6.0, 7.0, 10), supply="off", environment=env)
    profile = command_profile(scenario, DT, default_supply_flow=3.8e-4)
    assert profile.modes == {"a": "pressure", "b": "speed"}  # as the environment declares
    assert profile.environment_ports == ("a", "b")
    assert np.isnan(profile.references["a"]).all()
    np.testing.assert_allclose(profile.supply_flow_m3_s, 0.0)
    np.testing.assert_allclose(profile.valve_cmd_v, np.linspace(6.0, 7.0, 10))
    assert (profile.mode_code("a"), profile.mode_code("b")) == (3, 2)


def test_profile_defaults_and_errors():
    profile = command_profile(Scenario(0.005, port_a=PortSetup("torque", 2.0)), DT, 3.8e-4)
    np.testing.assert_allclose(profile.time_s, np.arange(5) * DT)
    np.testing.assert_allclose(profile.supply_flow_m3_s, 3.8e-4)
    table = profile.table()
    assert table["ref_speed_a_rad_s"].isna().all() and table["ref_pressure_a_pa"].isna().all()
    with pytest.raises(InputError, match="expected one value or 5 samples"):
        command_profile(Scenario(0.005, port_a=PortSetup("speed", np.zeros(4))), DT, 0.0)
    with pytest.raises(InputError, match="unknown port mode 'flow'"):
        command_profile(Scenario(0.005, port_a=PortSetup("flow", 1.0)), DT, 0.0)
    with pytest.raises(InputError, match="needs an environment"):
        command_profile(Scenario(0.005, port_a=PortSetup("environment")), DT, 0.0)
    with pytest.raises(InputError, match="positive number of seconds"):
        command_profile(Scenario(math.nan), DT, 0.0)


@pytest.mark.parametrize("column, unit", [
    ("speed_meas_a_rad_s", "rad/s"), ("pressure_true_b_pa", "Pa"), ("torque_cmd_a_nm", "N*m"),
    ("flow_a_m3_s", "m^3/s"), ("valve_cmd_v", "V"), ("oil_temp_c", "degC"), ("spool_pos", "dimensionless"),
    ("env_velocity_m_s", "m/s"), ("env_acceleration_m_s2", "m/s^2"), ("env_moment_arm_m", "m"),
    ("env_cylinder_force_n", "N"), ("env_boom_angle_rad", "rad"), ("time_s", "s"),
])
def test_column_units(column, unit):
    assert column_unit(column) == unit


def test_every_trace_column_has_a_unit():
    from hilqual.environments.dispatch import ENVIRONMENTS
    from hilqual.rig import TRACE_COLUMNS

    names = list(TRACE_COLUMNS) + [f"env_{n}" for cls in ENVIRONMENTS.values() for n in cls.signal_names]
    for name in names:
        column_unit(name)
    with pytest.raises(ValueError, match="no unit suffix"):
        column_unit("colour")


def test_rig_views(rig, fmu2, tmp_path):
    from hilqual.adapters import rig_view
    from hilqual.qualify.rigview import twin_view

    assert rig_view(TwinAdapter(rig)) == twin_view(rig)
    path = tmp_path / "rig.toml"
    path.write_text(f'[fmu]\nfile = "{fmu2}"\nsensor_full_scale = {{ pressure_a_pa = "3000 psi" }}\n')
    view = rig_view(make_adapter(str(path)))
    assert view.rig is None and view.torque_limit == rig["amplifier.torque_limit"]
    np.testing.assert_allclose(view.full_scale["pressure_a_pa"],
                               (psi_to_pa(3000.0), rig["sensors.adc_resolution"]))
    assert {"pressure_a_pa", "ref_speed_a_rad_s", "env_boom_angle_rad"} <= view.provided
    assert "flow_a_m3_s" not in view.provided
