"""ExperimentVariants: a sweep's experiments equal the whole loader's, errors included."""

from __future__ import annotations

import copy
import functools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hilqual.catalogue.index import catalogue_files, read_toml
from hilqual.catalogue.loader import experiment_from_data
from hilqual.catalogue.variants import ExperimentVariants
from hilqual.errors import CatalogueError
from hilqual.paths import DEFAULT_CATALOGUE
from hilqual.qualify.figures import load_figures

FILES = {path.stem.split("-")[0]: path for path in catalogue_files(DEFAULT_CATALOGUE)}


@functools.cache
def _figures():
    return load_figures()


@functools.cache
def _family(name: str):
    """(raw data, its variants) of a catalogue experiment (by figure prefix)."""
    data = read_toml(FILES[name])
    return data, ExperimentVariants(data, FILES[name], figures=_figures())


def _whole(name, overrides):
    data, _ = _family(name)
    return experiment_from_data(data, FILES[name], figures=_figures(), overrides=overrides)


def _same(fast, whole) -> None:
    assert fast == whole
    assert fast.model_dump() == whole.model_dump()
    assert fast.model_fields_set == whole.model_fields_set
    assert fast.setup.model_fields_set == whole.setup.model_fields_set
    assert (fast.source, fast.rig_path) == (whole.source, whole.rig_path)


def _outcome(make):
    try:
        return make()
    except CatalogueError as exc:
        return ("error", type(exc), str(exc))


def _assert_same_outcome(name, overrides) -> None:
    data, variants = _family(name)
    before = copy.deepcopy(data)
    fast = _outcome(lambda: variants(overrides))
    whole = _outcome(lambda: _whole(name, overrides))
    if isinstance(whole, tuple):
        assert fast == whole
    else:
        _same(fast, whole)
    assert data == before  # the shared raw data is never modified


@pytest.mark.parametrize("name", sorted(FILES))
def test_every_experiment_with_a_setup_override_equals_the_whole_loader(name):
    for overrides in ({"setup.oil_temperature": "31.2 degC"}, {"setup.supply_flow": "4 gpm"},
                      {"setup.oil_temperature": "88 degF", "setup.pressure_controller": "P2"},
                      {"setup.oil_temperature": "30 degC", "rig.hose.volume": "1e-4 m^3"}):
        _assert_same_outcome(name, overrides)
    assert _family(name)[1]({}) == _whole(name, None)


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(["C3", "P1", "Z4", "S3"]),
       celsius=st.floats(min_value=-400.0, max_value=400.0, allow_nan=False),
       unit=st.sampled_from(["degC", "K", "m", ""]))
def test_a_sampled_oil_temperature_equals_the_whole_loader(name, celsius, unit):
    """Valid or not (below absolute zero, a length, no unit): the same experiment, or the
    same error naming the file and key."""
    _assert_same_outcome(name, {"setup.oil_temperature": f"{celsius!r} {unit}"})


@pytest.mark.parametrize("overrides", [
    {"setup.supply": "regulated"},            # a bench runs on its own supply: cross-key
    {"setup.supply": "maybe"},                # not a supply mode
    {"setup.nonsense": 1},                    # not a setup key
    {"setup.oil_temperature.x": "1 degC"},    # a value is not a table
    {"setup": {"oil_temperature": "30 degC"}},  # a whole section goes the whole way
    {"duration": "1 s"}, {"metrics.x": 1}, {"ports.a.mode": "speed"},
    {"valve.command": {"kind": "hold", "level": "12 V"}},
    {"trace_baseline.signals": ["no_such_column"]},
])
def test_bad_or_other_overrides_give_the_whole_loaders_answer(overrides):
    for name in ("P1", "C3", "Z4"):
        _assert_same_outcome(name, overrides)


def test_only_section_keys_share_the_nominal():
    _, variants = _family("C3")
    fast = variants({"setup.oil_temperature": "40 degC"})
    assert fast.setup.oil_temperature == 40.0
    assert fast.ports is variants.nominal.ports and fast.metrics is variants.nominal.metrics
    assert variants({}) is variants.nominal


def test_the_cross_key_checks_run_on_every_variant(monkeypatch):
    import hilqual.catalogue.variants as variants_module

    calls = []
    real = variants_module._check_consistency
    monkeypatch.setattr(variants_module, "_check_consistency",
                        lambda *args: calls.append(args) or real(*args))
    variants = ExperimentVariants(*_family("C3")[0:1], FILES["C3"], figures=_figures())
    for t in (25, 31.5, 43):
        overrides = {"setup.oil_temperature": f"{t} degC"}
        _same(variants(overrides), _whole("C3", overrides))
    assert len(calls) == 3


@settings(max_examples=40, deadline=None)
@given(at=st.floats(min_value=-1.0, max_value=5.0, allow_nan=False),
       final=st.floats(min_value=-2.0, max_value=2.0, allow_nan=False),
       valve=st.floats(min_value=0.0, max_value=12.0, allow_nan=False))
def test_a_port_reference_and_a_valve_command_equal_the_whole_loader(at, final, valve):
    """Keys whose values the cross-key checks read (a step time after the duration, a command
    out of range): the checks run on the variant, with the whole loader's answer."""
    _assert_same_outcome("S3", {"ports.a.reference.at": f"{at!r} s",
                                "ports.a.reference.final": f"{final!r} normalized",
                                "valve.command.value": valve})
