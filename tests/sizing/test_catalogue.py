"""The actuator catalogue (reference_data/actuators/): bundled values and malformed files."""

import math

import numpy as np
import pytest

from hilqual.errors import InputError
from hilqual.rig import load_rig
from hilqual.sizing.catalogue import load_gear_motors, load_servo_motors

GOOD_SERVO = """
[[servo_motor]]
id = "m1"
name = "a motor"
source = "a datasheet"
rated_torque = { value = "10 N*m", source = "p. 1" }
rated_speed = { value = "3000 rpm", source = "p. 1" }
rotor_inertia = { value = "5 kg*cm^2", source = "p. 1" }
"""


def test_bundled_files_hold_the_thesis_rig():
    """R1, R2: the thesis's motor and gear motor, as in the rig file."""
    rig = load_rig()
    servo = {m.id: m for m in load_servo_motors()}["1FT6102-8AF71"]
    gear = {g.id: g for g in load_gear_motors()}["SNM2-95"]
    np.testing.assert_allclose(servo.rated_torque.si, rig["amplifier.torque_limit"], rtol=1e-15)
    np.testing.assert_allclose(servo.rated_speed.si, 3000 * 2 * math.pi / 60, rtol=1e-15)
    np.testing.assert_allclose(servo.rotor_inertia.si, rig["motor.rotor_inertia"], rtol=1e-15)
    np.testing.assert_allclose(gear.displacement.si, rig["gear_motor.displacement"], rtol=1e-15)
    np.testing.assert_allclose(gear.inertia.si, rig["gear_motor.inertia"], rtol=1e-15)
    assert "p. 101" in servo.rated_torque.source and "p. 101" in gear.displacement.source


def test_every_bundled_value_names_its_source():
    for entry in (*load_servo_motors(), *load_gear_motors()):
        assert entry.source
        for name in type(entry).model_fields:
            value = getattr(entry, name)
            if hasattr(value, "source"):
                assert value.source.strip(), f"{entry.id}.{name}"


def test_parses_units_into_si(tmp_path):
    path = tmp_path / "servo.toml"
    path.write_text(GOOD_SERVO)
    (motor,) = load_servo_motors(path)
    np.testing.assert_allclose(motor.rotor_inertia.si, 5e-4, rtol=1e-12)  # kg·cm² → kg·m²
    assert motor.rotor_inertia.text == "5 kg*cm^2" and motor.max_torque is None


@pytest.mark.parametrize(("text", "key", "problem"), [
    (GOOD_SERVO.replace('source = "a datasheet"', 'source = "a datasheet"\ncolour = "red"'),
     "servo_motor[0].colour", "unknown key"),
    (GOOD_SERVO.replace('rated_torque = { value = "10 N*m", source = "p. 1" }\n', ""),
     "servo_motor[0].rated_torque", "missing key"),
    (GOOD_SERVO.replace('{ value = "10 N*m", source = "p. 1" }', '{ value = "10 N*m" }'),
     "servo_motor[0].rated_torque", "source"),
    (GOOD_SERVO.replace('"10 N*m"', '"10 psi"'), "servo_motor[0].rated_torque", "dimension"),
    (GOOD_SERVO.replace('"10 N*m"', '"10"'), "servo_motor[0].rated_torque", "missing unit"),
    (GOOD_SERVO.replace('"10 N*m"', '"-10 N*m"'), "servo_motor[0].rated_torque", "positive"),
    (GOOD_SERVO.replace('"10 N*m", source', '"10 N*m", unit = "x", source'),
     "servo_motor[0].rated_torque", "unknown field"),
    (GOOD_SERVO + GOOD_SERVO, "servo_motor[1].id", "duplicate id"),
    ("title = 'motors'\n" + GOOD_SERVO, "title", "unknown key"),
    ("title = 'no motors'\n", "servo_motor", "missing key"),
    ("servo_motor = []\n", "servo_motor", "at least one"),
])
def test_malformed_servo_file_names_file_key_and_problem(tmp_path, text, key, problem):
    path = tmp_path / "servo.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=problem) as info:
        load_servo_motors(path)
    assert info.value.key == key and info.value.file == str(path)
    assert str(path) in str(info.value) and key in str(info.value)


def test_a_bare_volume_is_no_displacement(tmp_path):
    """'9.5 cm^3' would be read per radian (pint's rad is dimensionless): refused."""
    path = tmp_path / "gear.toml"
    path.write_text('[[gear_motor]]\nid = "g"\nname = "g"\nsource = "s"\n'
                    'displacement = { value = "9.5 cm^3", source = "s" }\n')
    with pytest.raises(InputError, match="per revolution") as info:
        load_gear_motors(path)
    assert info.value.key == "gear_motor[0].displacement"
    path.write_text(path.read_text().replace("cm^3", "cm^3/rev"))
    (gear,) = load_gear_motors(path)
    np.testing.assert_allclose(gear.displacement.si, 9.5e-6 / (2 * math.pi), rtol=1e-12)
    assert gear.inertia is None and gear.max_pressure is None


def test_missing_file_and_toml_syntax_error(tmp_path):
    with pytest.raises(InputError, match="no such servo motor file"):
        load_servo_motors(tmp_path / "absent.toml")
    path = tmp_path / "bad.toml"
    path.write_text("[[gear_motor]\nid = ")
    with pytest.raises(InputError, match="TOML syntax error") as info:
        load_gear_motors(path)
    assert info.value.file == str(path)
