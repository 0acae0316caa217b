"""FMU-rig files ([fmu] names, units, start values, sensor ranges) and malformed FMUs."""

import math

import numpy as np
import pytest

from fake_fmus import CONTRACT_VARIABLES, write_fake_fmu
from hilqual.adapters import FmuAdapter, FmuError, is_fmu_rig_file, make_adapter
from hilqual.adapters.fmu_rig import fmu_rig_from_fmu, load_fmu_rig
from hilqual.errors import InputError
from hilqual.rig import PortSetup, Scenario
from hilqual.catalogue.scenario import build_scenario
from hilqual.units import psi_to_pa


def _rig_file(tmp_path, fmu, body: str, name="rig.toml"):
    path = tmp_path / name
    path.write_text(f'[meta]\nname = "mapped"\ndescription = "test"\n\n[fmu]\nfile = "{fmu}"\n{body}',
                    encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def step_scenario():
    return Scenario(0.3, port_a=PortSetup("speed", np.r_[np.zeros(100), np.full(200, 20.0)]))


def test_units_are_converted_both_ways(tmp_path, fmu2, step_scenario):
    """References sent in rpm and speeds read in rpm give the same SI trace as SI names;
    a pressure read as kPa is 1000x the FMU's value (which is in Pa)."""
    plain = FmuAdapter(fmu2).run("x", step_scenario, 0)
    path = _rig_file(tmp_path, fmu2, """
[fmu.inputs]
ref_a = { variable = "ref_a", units = { speed = "rpm" } }
[fmu.outputs]
speed_meas_a_rad_s = { variable = "speed_meas_a_rad_s", unit = "rpm" }
pressure_a_pa = { variable = "pressure_a_pa", unit = "kPa" }
""")
    mapped = FmuAdapter(path).run("x", step_scenario, 0)
    # linear model, references scaled in and out: equal to rounding (a few ulps of 20 rad/s)
    np.testing.assert_allclose(mapped["speed_meas_a_rad_s"], plain["speed_meas_a_rad_s"],
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(mapped["ref_speed_a_rad_s"], plain["ref_speed_a_rad_s"])


def test_start_values_and_sensor_ranges(tmp_path, fmu2, step_scenario):
    path = _rig_file(tmp_path, fmu2, 'start = { speed_gain = 2.0 }\n'
                     'sensor_full_scale = { pressure_a_pa = "3000 psi" }\n')
    adapter = make_adapter(str(path))
    assert adapter.kind == "fmu" and is_fmu_rig_file(path)
    trace = adapter.run("x", step_scenario, 0)
    # DC gain 2: the speed settles at twice the 20 rad/s reference (0.2 s ~ 17 time constants)
    np.testing.assert_allclose(trace["speed_meas_a_rad_s"].iloc[-1], 40.0, rtol=1e-3)
    np.testing.assert_allclose(adapter.sensor_full_scale()["pressure_a_pa"], psi_to_pa(3000.0))
    info = adapter.describe()
    assert info["name"] == "mapped" and len(info["rig_file_sha256"]) == 64


def test_initial_pressure_reaches_the_fmu(fmu2, experiment):
    """P4 starts port A at its reference's first value (300 psi): the FMU's parameter."""
    adapter = FmuAdapter(fmu2)
    scenario = build_scenario(experiment("P4-pressure-chirp-flow"), adapter.parameters)
    trace = adapter.run("P4", scenario, 0)
    np.testing.assert_allclose(trace["pressure_a_pa"].iloc[0], psi_to_pa(300.0), rtol=1e-12)
    assert trace.attrs["fmu_not_applied"] == []


@pytest.mark.parametrize("body, key, problem", [
    ("colour = 1\n", "fmu.colour", "Extra inputs"),
    ('[fmu.outputs]\npressure_a_pa = { variable = "nope" }\n', "fmu.outputs.pressure_a_pa", "no output variable 'nope'"),
    ('[fmu.outputs]\nflux_capacitor = "x"\n', "fmu.outputs.flux_capacitor", "not a trace column"),
    ('[fmu.outputs]\nref_speed_a_rad_s = "x"\n', "fmu.outputs.ref_speed_a_rad_s", "harness writes"),
    ('[fmu.inputs]\nref_b = "missing_ref"\n', "fmu.inputs.ref_b", "missing required input variable 'missing_ref'"),
    ('[fmu.inputs]\nthrottle = "x"\n', "fmu.inputs.throttle", "unknown harness input"),
    ('[fmu.outputs]\npressure_a_pa = { variable = "pressure_a_pa", unit = "m" }\n', "fmu.outputs.pressure_a_pa", "not a unit of Pa"),
    ('start = { nothing = 1 }\n', "fmu.start.nothing", "no parameter or input"),
    ('start = { initial_pressure_a_pa = 1 }\n', "fmu.start.initial_pressure_a_pa", "set by the harness"),
    ('sensor_full_scale = { speed_a_rad_s = "1 rad/s" }\n', "fmu.sensor_full_scale.speed_a_rad_s", "pressure column"),
])
def test_bad_fmu_rig_file(tmp_path, fmu2, body, key, problem):
    path = _rig_file(tmp_path, fmu2, body)
    with pytest.raises(FmuError, match=problem) as caught:
        load_fmu_rig(path)
    assert caught.value.file == str(path) and caught.value.key == key


def test_fmu_rig_file_without_fmu_file(tmp_path):
    path = tmp_path / "rig.toml"
    path.write_text('[fmu]\nfile = "absent.fmu"\n', encoding="utf-8")
    with pytest.raises(FmuError, match="no such FMU file") as caught:
        make_adapter(str(path))
    assert caught.value.file.endswith("absent.fmu")


@pytest.mark.parametrize("options, problem", [
    ({"version": "1.0"}, "FMI version 1.0 is not supported"),
    ({"co_simulation": False, "model_exchange": True}, "model exchange only"),
    ({"binary": False}, "no binary for this platform"),
    ({"variables": CONTRACT_VARIABLES[:4] + CONTRACT_VARIABLES[5:]}, "missing required input variable 'ref_b'"),
    ({"variables": CONTRACT_VARIABLES[:5]}, "none of the trace outputs"),
    ({"units": {"pressure_a_pa": "m"}}, "declares unit 'm', which is not convertible to Pa"),
])
def test_malformed_fmu(tmp_path, options, problem):
    path = write_fake_fmu(tmp_path / "model.fmu", **options)
    with pytest.raises(FmuError, match=problem) as caught:
        make_adapter(str(path))
    assert caught.value.file == str(path.resolve())
    assert isinstance(caught.value, InputError)  # the CLI's exit code 2


def test_declared_units_are_used(tmp_path):
    path = write_fake_fmu(tmp_path / "model.fmu", units={"pressure_a_pa": "bar"})
    conversion = fmu_rig_from_fmu(path).outputs["pressure_a_pa"].to_si
    np.testing.assert_allclose([conversion.scale, conversion.offset], [1e5, 0.0])


@pytest.mark.parametrize("content, problem", [
    (b"hello", "not a zip archive"),
    (None, "no modelDescription.xml"),
])
def test_not_an_fmu(tmp_path, content, problem):
    import zipfile

    path = tmp_path / "model.fmu"
    if content is None:
        with zipfile.ZipFile(path, "w") as archive:
            archive.writestr("readme.txt", "no model here")
    else:
        path.write_bytes(content)
    with pytest.raises(FmuError, match=problem):
        make_adapter(str(path))


def test_celsius_offsets():
    from hilqual.adapters.fmu_rig import Conversion

    conversion = Conversion.between("degF", "degC")
    np.testing.assert_allclose(conversion.apply(212.0), 100.0)
    np.testing.assert_allclose(conversion.inverse().apply(100.0), 212.0)
    assert math.isclose(Conversion.between("bar", "Pa").scale, 1e5)
