"""RigParameters.with_overrides, its hash put together per section and the quiet rig: equal
to loading the file with the same values, to the bit."""

from __future__ import annotations

import hashlib
import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hilqual.errors import RigFileError
from hilqual.rig import RIG_SCHEMA, load_rig
from hilqual.rig.params import _section_json, _values_sha256
from hilqual.rig.twin import QUIET_VALUES, quiet_rig

RIG = load_rig()
KEYS = sorted(f"{s}.{k}" for s, keys in RIG_SCHEMA.items() for k in keys
              if not s == "timing" and not (s == "amplifier" and k in (
                  "clock_period", "command_latency", "speed_latency", "speed_sample_offset"))
              and s != "valve")
_UNIT = {f"{s}.{k}": spec.unit for s, keys in RIG_SCHEMA.items() for k, spec in keys.items()}


def _as_written(rig):
    return ({s: dict(v) for s, v in rig.values.items()}, [list(v) for v in rig.values.values()],
            dict(rig.texts), dict(rig.sources), dict(rig.fitted_to), dict(rig.uncertain),
            dict(rig.meta), rig.name, rig.file, rig.sha256)


def _scaled(key: str, factor: float) -> str:
    unit = _UNIT[key]
    value = RIG[key] * factor
    if unit == "degC":
        value = min(max(RIG[key] + factor - 1.0, -30.0), 70.0)
    return f"{value!r} {unit}"


overrides = st.dictionaries(st.sampled_from(KEYS), st.floats(0.5, 1.0), min_size=1,
                            max_size=6).map(lambda d: {k: _scaled(k, f) for k, f in d.items()})


@settings(max_examples=40, deadline=None)
@given(overrides)
def test_with_overrides_equals_the_file_loaded_with_them(values):
    assert _as_written(RIG.with_overrides(values)) == _as_written(load_rig(None, values))


def _values_of(rig):
    return {s: dict(v) for s, v in rig.values.items()}, rig.sha256


@settings(max_examples=25, deadline=None)
@given(overrides, overrides)
def test_chained_and_quiet_rigs_hold_the_values_of_the_whole_way(first, second):
    """A rig overridden again holds the values (and hash) of the file loaded with both; its
    quiet rig those of the file loaded with both and the quiet values."""
    chained = RIG.with_overrides(first).with_overrides(second)
    assert _values_of(chained) == _values_of(load_rig(None, {**first, **second}))
    assert _values_of(quiet_rig(chained)) == _values_of(load_rig(None, {
        **first, **second, **QUIET_VALUES}))
    assert _as_written(quiet_rig(chained)) == _as_written(chained.with_overrides(QUIET_VALUES))


section = st.dictionaries(st.text(min_size=1, max_size=8),
                          st.floats(allow_nan=True, allow_infinity=True), max_size=6)


@settings(max_examples=100, deadline=None)
@given(st.dictionaries(st.text(min_size=1, max_size=8), section, max_size=6))
def test_the_hash_text_put_together_is_json_dumps_sorted(values):
    fragments = {name: _section_json(table) for name, table in values.items()}
    expected = hashlib.sha256(json.dumps(values, sort_keys=True).encode()).hexdigest()
    assert _values_sha256(values, fragments) == expected


def test_an_overridden_section_is_new_and_the_others_are_shared():
    rig = RIG.with_overrides({"hose.volume": "1.5e-4 m^3"})
    assert rig.values["hose"] is not RIG.values["hose"] and rig["hose.volume"] == 1.5e-4
    assert rig.values["motor"] is RIG.values["motor"]
    assert RIG["hose.volume"] != 1.5e-4


@pytest.mark.parametrize("values, key", [
    ({"hose.volume": "1 m"}, "hose.volume"), ({"hose.volume": "-1 m^3"}, "hose.volume"),
    ({"hose.volume": "1e-4 m^3", "motor.inertia": "1 kg*m^2"}, "motor.inertia"),
    ({"timing.plant_substep": "0.3 ms"}, "timing.plant_substep"),
])
def test_a_bad_override_is_the_files_error(values, key):
    with pytest.raises(RigFileError) as fast:
        RIG.with_overrides(values)
    assert f"'{key}'" in str(fast.value) and RIG.file in str(fast.value)
    if "motor.inertia" not in values:  # the file loader names an unknown key in its own words
        with pytest.raises(RigFileError) as whole:
            load_rig(None, values)
        assert str(fast.value) == str(whole.value)
