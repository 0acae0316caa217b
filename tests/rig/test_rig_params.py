"""Rig files: loading, provenance, and bad input named by file and key."""

import re
from pathlib import Path

import numpy as np
import pytest

from hilqual.errors import RigFileError
from hilqual.rig import RIG_SCHEMA, default_rig_path, load_rig


def _write_variant(tmp_path: Path, pattern: str, replacement: str) -> Path:
    text = default_rig_path().read_text()
    new, count = re.subn(pattern, replacement, text, count=1, flags=re.M)
    assert count == 1, pattern
    path = tmp_path / "rig.toml"
    path.write_text(new)
    return path


def test_every_parameter_has_unit_text_and_source(rig):
    for section, specs in RIG_SCHEMA.items():
        for key in specs:
            dotted = f"{section}.{key}"
            assert rig.sources[dotted].strip(), f"{dotted} has no source"
            assert np.isfinite(rig[dotted])


def test_thesis_values_in_si(rig):
    # appendix p. 101 (R1, R2): 0.58 in^3/rev -> 1.513e-6 m^3/rad; total inertia ~0.0120 kg m^2
    np.testing.assert_allclose(rig["gear_motor.displacement"], 1.5127e-6, rtol=1e-4)
    total = rig["motor.rotor_inertia"] + rig["motor.coupling_inertia"] + rig["gear_motor.inertia"]
    np.testing.assert_allclose(total, 0.01198, rtol=1e-3)
    np.testing.assert_allclose(rig["amplifier.torque_limit"], 19.5)


def test_hash_changes_with_a_value(rig):
    other = rig.with_overrides({"motor.rotor_inertia": "0.0198 kg*m^2"})
    assert other.sha256 != rig.sha256
    assert other.sources["motor.rotor_inertia"].startswith("override")
    assert rig.with_overrides({}).sha256 == rig.sha256


@pytest.mark.parametrize(
    ("pattern", "replacement", "key", "message"),
    [
        (r"^rotor_inertia = .*$", 'rotor_inertia = { value = "9.9e-3", source = "x" }', "motor.rotor_inertia", "missing unit"),
        (r"^rotor_inertia = .*$", 'rotor_inertia = { value = "-9.9e-3 kg*m^2" }', "motor.rotor_inertia", "must be >"),
        (r"^volume = .*$", 'volume = { value = "-1e-4 m^3" }', "hose.volume", "must be >"),
        (r"^volume = .*$", 'volume = { value = "1e-4 m^3" }\nvolumee = "1 m^3"', "hose.volumee", "unknown rig parameter; did you mean .hose.volume."),
        (r"^rotor_inertia = .*$", 'rotor_inertia = { value = "9.9e-3 N*m" }', "motor.rotor_inertia", "dimension"),
        (r"^plant_substep = .*$", 'plant_substep = { value = "0.3 ms" }', "timing.plant_substep", "does not divide"),
        (r"^\[thermal\]$", "[thermals]\n[thermal]", "thermals", "unknown section"),
        (r"^clock_period = .*$", 'clock_period = { value = "4.5 ms" }', "amplifier.clock_period", "whole number"),
    ],
)
def test_bad_rig_file_names_file_and_key(tmp_path, pattern, replacement, key, message):
    path = _write_variant(tmp_path, pattern, replacement)
    with pytest.raises(RigFileError, match=message) as info:
        load_rig(path)
    assert info.value.file == str(path)
    assert info.value.key == key
    assert str(path) in str(info.value) and key in str(info.value)


def test_toml_syntax_error(tmp_path):
    path = _write_variant(tmp_path, r"^\[motor\]$", "[motor")
    with pytest.raises(RigFileError, match="TOML syntax error"):
        load_rig(path)


def test_unknown_override_key(rig):
    with pytest.raises(RigFileError, match="unknown rig parameter") as info:
        rig.with_overrides({"motor.inertia": "1 kg*m^2"})
    assert info.value.key == "motor.inertia"


def test_unknown_rig_name():
    with pytest.raises(RigFileError, match="no such rig file"):
        load_rig("no-such-rig")
