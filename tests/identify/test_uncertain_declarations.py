"""Uncertain parameters declared in the rig and environment files."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tomlkit

from hilqual.environments.base import REFERENCE_DIR, load_parameter_file, uncertain_parameters
from hilqual.errors import InputError, RigFileError
from hilqual.rig import load_rig
from hilqual.rig.params import default_rig_path


def test_bulk_modulus_declaration_as_written(rig):
    declared = rig.uncertain["hose.bulk_modulus"]
    np.testing.assert_allclose([declared.low, declared.high, declared.prior],
                               [0.4e9, 1.4e9, 0.9e9], rtol=1e-12)  # exact decimal conversions
    assert declared.scale == "log" and "bulk modulus" in declared.source
    assert declared.texts == {"low": "0.4e9 Pa", "high": "1.4e9 Pa"}


def test_every_declaration_contains_its_value_and_has_a_source(rig):
    """Invariant of the shipped file: each of the 54 ranges the rig file states is declared,
    holds the value, says where it comes from; log scales have positive bounds."""
    assert len(rig.uncertain) == 54
    for key, declared in rig.uncertain.items():
        assert declared.contains(rig[key]), key
        assert declared.source.strip(), key
        assert declared.low < declared.high
        if declared.scale == "log":
            assert declared.low > 0, key
    # discrete values are not declared: an optimiser would give them fractional values
    assert "gear_motor.tooth_count" not in rig.uncertain
    assert "amplifier.speed_sample_offset" not in rig.uncertain


def test_overrides_keep_the_other_declarations_and_drop_their_own(rig):
    moved = rig.with_overrides({"hose.bulk_modulus": "2e9 Pa"})  # a what-if beyond the range
    assert "hose.bulk_modulus" not in moved.uncertain
    assert set(moved.uncertain) == set(rig.uncertain) - {"hose.bulk_modulus"}
    assert moved.uncertain["hose.volume"] == rig.uncertain["hose.volume"]


def _rig_with(tmp_path, key: str, uncertain: dict):
    document = tomlkit.parse(default_rig_path().read_text(encoding="utf-8"))
    section, _, name = key.partition(".")
    entry = document[section][name]
    table = tomlkit.inline_table()
    table.update(uncertain)
    entry["uncertain"] = table
    path = tmp_path / "rig.toml"
    path.write_text(tomlkit.dumps(document), encoding="utf-8")
    return path


#: a valid declaration of hose.bulk_modulus (the shipped range, a short source)
_VALID = {"low": "0.4e9 Pa", "high": "1.4e9 Pa", "scale": "log", "source": "s"}


def _declared(**change) -> dict:
    """:data:`_VALID` with ``change`` applied (None drops a field)."""
    return {k: v for k, v in {**_VALID, **change}.items() if v is not None}


BULK = "hose.bulk_modulus.uncertain"


@pytest.mark.parametrize("uncertain, key, problem", [
    (_declared(low="1.0e9 Pa"), BULK, "do not contain the value"),
    (_declared(low="1.4e9 Pa", high="0.4e9 Pa"), BULK, "must be below high"),
    (_declared(low="0.4e9 m"), BULK + ".low", "dimension"),
    (_declared(scale="cubic"), BULK + ".scale", "linear, log"),
    (_declared(width=2), BULK, "unknown field 'width'"),
    (_declared(source=None), BULK, "missing 'source'"),
    (_declared(source=" "), BULK + ".source", "source"),
    (_declared(low="-1 Pa", scale="linear"), BULK + ".low", "must be > 0"),
    (_declared(low="0 N*m", high="0.5 N*m"), "gear_motor.coulomb_torque.uncertain.low",
     "log scale needs positive bounds"),
    (_declared(prior="2e9 Pa"), BULK + ".prior", "outside"),
])
def test_bad_declarations_name_file_and_key(tmp_path, uncertain, key, problem):
    target = key.split(".uncertain")[0]
    path = _rig_with(tmp_path, target, uncertain)
    with pytest.raises(RigFileError, match=problem) as raised:
        load_rig(path)
    assert raised.value.key == key and raised.value.file == str(path)


def test_a_prior_other_than_the_value(tmp_path):
    path = _rig_with(tmp_path, "hose.bulk_modulus", _declared(prior="1.1e9 Pa"))
    declared = load_rig(path).uncertain["hose.bulk_modulus"]
    np.testing.assert_allclose(declared.prior, 1.1e9, rtol=1e-12)
    assert declared.as_written()["prior"] == "1.1e9 Pa"


def test_environment_declarations():
    backhoe = uncertain_parameters(REFERENCE_DIR / "backhoe_4410.toml", ("parameters",))
    assert set(backhoe) == {"area_cap", "boom_mass", "cg_distance", "coulomb_friction",
                            "pressure_friction", "viscous_friction"}
    np.testing.assert_allclose([backhoe["coulomb_friction"].low, backhoe["coulomb_friction"].high],
                               [100.0, 1500.0])
    # 2-3.5 in bore as areas, in SI: pi/4 (0.0508 m)^2 .. pi/4 (0.0889 m)^2, to the 4 digits written
    np.testing.assert_allclose([backhoe["area_cap"].low, backhoe["area_cap"].high],
                               [math.pi / 4 * 0.0508**2, math.pi / 4 * 0.0889**2], rtol=2e-4)
    cylinder = uncertain_parameters(REFERENCE_DIR / "infinite_cylinder.toml",
                                    ("parameters", "flow_to_pressure"))
    assert set(cylinder) == {"area_cap", "acceleration_filter_cutoff"}


def _environment_file(tmp_path, uncertain: str):
    path = tmp_path / "env.toml"
    path.write_text(f'[parameters.mass]\nvalue = "100 kg"\nsource = "s"\nuncertain = {uncertain}\n',
                    encoding="utf-8")
    return path


@pytest.mark.parametrize("uncertain, key, problem", [
    ('{ low = "50 m", high = "150 kg", scale = "linear", source = "s" }',
     "parameters.mass.uncertain.low", "dimension"),
    ('{ low = "150 kg", high = "250 kg", scale = "linear", source = "s" }',
     "parameters.mass.uncertain", "do not contain the value"),
    ('{ low = "50 kg", high = "150 kg", scale = "linear" }',
     "parameters.mass.uncertain", "missing 'source'"),
    ('"50 kg"', "parameters.mass.uncertain", "must be a table"),
])
def test_bad_environment_declarations(tmp_path, uncertain, key, problem):
    path = _environment_file(tmp_path, uncertain)
    with pytest.raises(InputError, match=problem) as raised:
        load_parameter_file(path, ("parameters",))
    assert raised.value.key == key and raised.value.file == str(path)


def test_environment_values_unchanged_by_declarations():
    values, sources = load_parameter_file(REFERENCE_DIR / "backhoe_4410.toml", ("parameters",))
    assert values["coulomb_friction"] == "300 N" and "Coulomb" in sources["coulomb_friction"]
