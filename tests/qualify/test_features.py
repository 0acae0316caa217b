"""The real-backhoe features (reference_data/backhoe/features.toml) held against a run."""

import math

import pytest

from hilqual.errors import CatalogueError
from hilqual.qualify.features import (band_text, evaluate_features, features_file, first_number,
                                      in_band, load_features, sweep_index)


def test_features_have_provenance():
    features = {f.id: f for f in load_features()}
    assert {"cap_near_zero_lowering", "cap_never_above_500", "all_below_1500",
            "rising_with_velocity", "stop_oscillation_4_7_hz",
            "deadband_start_5_4_v"} <= set(features)
    for f in features.values():
        assert f.quote and f.figure and (f.page or f.page_note)
    assert math.isclose(features["stop_oscillation_4_7_hz"].value, 4.7)
    assert features["stop_oscillation_4_7_hz"].page == 92
    assert features["cap_never_above_500"].band == {"at_most": 500.0}
    assert math.isclose(features["deadband_start_5_4_v"].value, 5.4)
    assert features["deadband_start_5_4_v"].kind == "context"


@pytest.mark.parametrize("old, new, message", [
    ('id = "all_below_1500"', 'id = "all_below_1500"\ncolour = "red"', "unknown key 'colour'"),
    ('id = "all_below_1500"', 'id = "cap_never_above_500"', "duplicate feature id"),
    ('band = { at_most = 500.0 }', 'band = { below = 500.0 }', "band must have one of"),
    ('kind = "context"', 'kind = "maybe"', "kind must be 'fidelity' or 'context'"),
])
def test_feature_file_errors_name_file_and_key(tmp_path, old, new, message):
    bad = tmp_path / "features.toml"
    text = features_file().read_text()
    assert old in text
    bad.write_text(text.replace(old, new, 1))
    with pytest.raises(CatalogueError, match=message) as info:
        load_features(bad)
    assert str(bad) in str(info.value) and "feature[" in str(info.value)


def _by_feature(records):
    return {r["feature"]: r for r in records}


def test_evaluate_features_against_results():
    exps = [{"id": "B4-boom-cycles", "metrics": {"peak_pressure_cap_psi": {"value": 610.0},
                                                 "peak_pressure_psi": {"value": 1200.0}}},
            {"id": "B6-boom-stop-inertia", "sweep": {"environment.inertia": [
                "1000 kg*m^2", "250 kg*m^2"]}, "metrics": {"frequency_hz": {"value": [2.3, 4.9]}}}]
    records = _by_feature(evaluate_features(exps))
    assert records["cap_never_above_500"]["verdict"] == "fail"
    assert records["cap_never_above_500"]["experiment"] == "B4-boom-cycles"
    assert records["all_below_1500"]["verdict"] == "pass"
    stop = records["stop_oscillation_4_7_hz"]
    assert math.isclose(stop["measured"], 4.9) and stop["verdict"] == "pass"
    assert stop["at"] == {"key": "environment.inertia", "value": "250 kg*m^2"}
    missing = records["cap_near_zero_lowering"]
    assert missing["verdict"] == "missing" and missing["experiment"] == ""
    assert "no experiment B3 with metric mean_pressure_cap_lowering_psi" in missing["note"]
    for record in records.values():   # the keys results.json schema 2 names
        assert {"feature", "experiment", "metric", "measured", "band", "verdict",
                "source"} <= set(record)


def test_context_feature_has_no_verdict():
    feature = next(f for f in load_features() if f.kind == "context")
    exps = [{"id": f"{feature.experiments[0]}-x", "metrics": {feature.metric: {"value": 5.5}}}]
    record = _by_feature(evaluate_features(exps, [feature]))[feature.id]
    assert record["verdict"] == "context"


def test_nan_measured_is_missing():
    exps = [{"id": "B4-x", "metrics": {"peak_pressure_psi": {"value": None}}}]
    record = _by_feature(evaluate_features(exps))["all_below_1500"]
    assert record["verdict"] == "missing" and record["measured"] is None


@pytest.mark.parametrize("value, band, inside", [
    (500.0, {"at_most": 500.0}, True), (500.1, {"at_most": 500.0}, False),
    (4.0, {"approx": 4.7, "tolerance": 0.15}, True), (3.9, {"approx": 4.7, "tolerance": 0.15},
                                                     False),
    (4.0, {"between": [4.0, 5.4]}, True), (1.0, {"approx": 0.0, "absolute": 1.0}, True),
])
def test_in_band(value, band, inside):
    assert in_band(value, band) is inside


def test_band_text_and_numbers():
    assert band_text({"at_most": 500.0}, "psi") == "≤ 500 psi"
    assert band_text({"approx": 4.7, "tolerance": 0.15}, "Hz") == "4.7 Hz ± 15 %"
    assert first_number("250 kg*m^2") == 250.0 and first_number("none") is None
    exp = {"sweep": {"environment.inertia": ["1000 kg*m^2", "250.0 kg*m^2"]}}
    assert sweep_index(exp, "environment.inertia", "250 kg*m^2") == 1
    assert sweep_index(exp, "environment.mass", "250") is None
