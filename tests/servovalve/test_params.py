"""The servo-valve rig file: every value with unit and source, validation that names file and
key, overrides of its own and of the bench's values, and the harness side's view."""

import re

import numpy as np
import pytest

from hilqual.errors import RigFileError
from hilqual.rig import load_rig
from hilqual.servovalve import SERVO_SCHEMA, is_servo_rig_file, load_servo_rig
from hilqual.servovalve.params import RIG_TYPE
from hilqual.units import ureg

from servovalve_data import RIG_FILE


def _text(tmp_path, edit):
    text = edit(RIG_FILE.read_text(encoding="utf-8"))
    path = tmp_path / "servo.toml"
    path.write_text(text.replace('rig = "gatech-2005"', f'rig = "{load_rig().file}"'),
                    encoding="utf-8")
    return path


def test_every_value_has_a_unit_and_a_source(servo_rig):
    for section, specs in SERVO_SCHEMA.items():
        for key in specs:
            dotted = f"{section}.{key}"
            assert servo_rig.sources[dotted].strip(), dotted
            assert servo_rig.texts[dotted].strip(), dotted
    assert servo_rig.meta["type"] == RIG_TYPE
    assert servo_rig.bench.name == "gatech-2005"


def test_known_values(servo_rig):
    # K1 (thesis p. 12): the simulator's valves, 80 Hz at -90 deg
    np.testing.assert_allclose(servo_rig["servo_valve.natural_frequency"], 80.0)
    np.testing.assert_allclose(servo_rig["servo_valve.rated_flow"],
                               ureg.Quantity(38, "L/min").m_as("m^3/s"), rtol=1e-12)
    assert servo_rig.extra_supply
    assert servo_rig.fitted_to["flow_meter.zero_offset"] == ("K2",)
    # bench values read through the servo rig: the motor rig's own
    np.testing.assert_allclose(servo_rig["hose.volume"], load_rig()["hose.volume"])


def test_the_servo_file_is_told_apart():
    assert is_servo_rig_file("servo-valve-ramden") and is_servo_rig_file(RIG_FILE)
    assert not is_servo_rig_file("gatech-2005") and not is_servo_rig_file(None)
    assert not is_servo_rig_file("no-such-rig")


@pytest.mark.parametrize("edit, key, problem", [
    (lambda t: t.replace("rated_flow = {", "rated_flw = {"), "servo_valve.rated_flw",
     "did you mean 'servo_valve.rated_flow'"),
    (lambda t: t.replace('"80 Hz"', '"80 bar"'), "servo_valve.natural_frequency", "dimension"),
    (lambda t: t.replace('"0.7", source', '"-0.7", source'), "servo_valve.damping", "must be >"),
    (lambda t: t.replace('type = "servo_valve"', 'type = "motor"'), "meta.type", "servo_valve"),
    (lambda t: t + "\n[amplifier]\nclock_period = \"4 ms\"\n", "amplifier", "unknown section"),
    (lambda t: t.replace('rig = "gatech-2005"', 'rig = "absent-rig"'), "bench.rig", "no such bench"),
    (lambda t: re.sub(r"\nextra_supply = .*\n", "\n", t), "servo_supply.extra_supply",
     "missing parameter"),
])
def test_bad_files_name_the_file_and_key(tmp_path, edit, key, problem):
    path = _text(tmp_path, edit)
    with pytest.raises(RigFileError, match=re.escape(problem)) as info:
        load_servo_rig(path)
    assert info.value.key == key and info.value.file == str(path)


def test_overrides_own_and_bench_values(servo_rig):
    changed = servo_rig.with_overrides({"servo_supply.extra_supply": "0",
                                        "valve.compensator_time_constant": "5 ms"})
    assert not changed.extra_supply and servo_rig.extra_supply
    np.testing.assert_allclose(changed["valve.compensator_time_constant"], 5e-3)
    assert changed.sha256 != servo_rig.sha256
    assert changed.sources["servo_supply.extra_supply"] == "override"
    # equal to loading the file with the same overrides
    loaded = load_servo_rig("servo-valve-ramden", {"servo_supply.extra_supply": "0",
                                                   "valve.compensator_time_constant": "5 ms"})
    assert loaded.sha256 == changed.sha256
    with pytest.raises(RigFileError, match="did you mean 'servo_valve.damping'"):
        servo_rig.with_overrides({"servo_valve.dampin": "0.5"})
    with pytest.raises(RigFileError, match="unknown rig parameter"):
        servo_rig.with_overrides({"motor.inertia": "1 kg*m^2"})


def test_harness_parameters(servo_rig):
    """What build_scenario and the environments read, under the servo rig's name and hash."""
    harness = servo_rig.harness_parameters()
    assert harness.name == "servo-valve-ramden" and harness.sha256 == servo_rig.sha256
    assert harness.file == str(RIG_FILE)
    np.testing.assert_allclose(harness["timing.controller_step"], 1e-3)
    np.testing.assert_allclose(harness["gear_motor.displacement"],
                               servo_rig.bench["gear_motor.displacement"])
    np.testing.assert_allclose(harness["servo_valve.damping"], 0.7)
    assert harness.fitted_to["flow_meter.zero_offset"] == ("K2",)
    # the bench's values chosen with figures stay fitted on the servo rig (P4's compensator)
    assert "P4" in harness.fitted_to["valve.compensator_time_constant"]
    assert "valve.compensator_time_constant" in harness.fitted_figures()["P4"]
    # the motors' and their controllers' values do not act on this rig
    assert not any(k.startswith(("speed_controller.", "gear_motor.", "amplifier."))
                   for k in harness.fitted_to)
