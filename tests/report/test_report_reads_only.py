"""The report renders what the run wrote and computes nothing: no frequency response, no
rig file, no feature band, no trace comparison, no simulation."""

import importlib
import json

import pytest
from demo_run import write_demo_run

from hilqual.report.content import build_content


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return write_demo_run(tmp_path_factory.mktemp("reads") / "run")


def _refuse(*args, **kwargs):
    raise AssertionError("the report must only read what the run wrote")


@pytest.mark.parametrize("module, name", [
    ("hilqual.metrics", "frequency_response"), ("hilqual.metrics.frequency", "frequency_response"),
    ("hilqual.metrics", "compare_traces"), ("hilqual.rig.params", "load_rig"),
    ("hilqual.rig.scenario", "run_scenario"), ("hilqual.rig.twin", "simulate"), ("hilqual.qualify.features", "evaluate_features"),
    ("hilqual.qualify.features", "load_features"),
    ("hilqual.qualify.comparison", "reference_comparisons"),
    ("hilqual.qualify.comparison", "compare_reference"),
])
def test_nothing_is_computed(run_dir, monkeypatch, module, name):
    monkeypatch.setattr(importlib.import_module(module), name, _refuse)
    content = build_content(run_dir)
    assert any(p.title == "Frequency response" and "bode" in p.key
               for e in content.experiments for p in e["plots"])
    assert content.rig["rows"] and content.citations["rows"]
    assert content.backhoe["features"] and content.backhoe["comparisons"]


def _edit(run_dir, tmp_path, change):
    import shutil

    copy = tmp_path / "run"
    shutil.copytree(run_dir, copy)
    doc = json.loads((copy / "results.json").read_text())
    change(doc, copy)
    (copy / "results.json").write_text(json.dumps(doc))
    return build_content(copy)


def _s1(content):
    return next(e for e in content.experiments if e["id"] == "S1-speed-chirp")


def test_missing_frequency_response_file_said(run_dir, tmp_path):
    content = _edit(run_dir, tmp_path,
                    lambda doc, d: (d / "traces" / "S1-speed-chirp.frf.json").unlink())
    bode = [p for p in _s1(content)["plots"] if p.title == "Frequency response"]
    assert len(bode) == 1 and "frequency-response file missing" in bode[0].caption


def test_no_frequency_responses_key_said(run_dir, tmp_path):
    def drop(doc, _):
        for exp in doc["experiments"]:
            exp.pop("frequency_responses")

    bode = [p for p in _s1(_edit(run_dir, tmp_path, drop))["plots"]
            if p.title == "Frequency response"]
    assert "No frequency response recorded by this run" in bode[0].caption
    assert "does not compute one" in bode[0].caption


def test_bad_frequency_response_file_said(run_dir, tmp_path):
    def shorten(doc, d):
        path = d / "traces" / "S1-speed-chirp.frf.json"
        frf = json.loads(path.read_text())
        frf["phase_deg"] = frf["phase_deg"][:-1]
        path.write_text(json.dumps(frf))

    bode = [p for p in _s1(_edit(run_dir, tmp_path, shorten))["plots"]
            if p.title == "Frequency response"]
    assert "different lengths" in bode[0].caption


def test_rig_table_is_the_run_record(run_dir):
    """The parameters results.json recorded, with what each was fitted to."""
    rows = {r["key"]: r for r in build_content(run_dir).rig["rows"]}
    assert rows["speed_controller.kp"]["value"] == "0.35 N*m*s/rad"
    assert rows["speed_controller.kp"]["fitted_to"] == "S1, S3"
    assert rows["motor.rotor_inertia"]["fitted_to"] == "—"


def test_citations_are_the_run_record(run_dir):
    content = build_content(run_dir)
    assert [r["key"] for r in content.citations["rows"]] == [
        "Driscoll2005", "Manring2002", "Welch1967", "Kontz2005", "LBNLFunnel"]


def _second_file(doc, d, *, same: bool, output: str = "speed_meas_a_rad_s"):
    """S1 gets a second metric's frequency-response file: the same response or another."""
    frf = json.loads((d / "traces" / "S1-speed-chirp.frf.json").read_text())
    if not same:
        frf["magnitude_db"] = [v - 1.0 for v in frf["magnitude_db"]]
    frf["metric"] = "magnitude_slope_db_per_decade"
    (d / "traces" / "S1-speed-chirp.slope.frf.json").write_text(json.dumps(frf))
    exp = next(e for e in doc["experiments"] if e["id"] == "S1-speed-chirp")
    exp["frequency_responses"].append({**exp["frequency_responses"][0],
                                       "metric": "magnitude_slope_db_per_decade",
                                       "file": "traces/S1-speed-chirp.slope.frf.json",
                                       "output": output})


def test_one_response_of_several_metrics_drawn_once(run_dir, tmp_path):
    """Two metrics' files holding the same response are one Bode plot naming both."""
    content = _edit(run_dir, tmp_path, lambda doc, d: _second_file(doc, d, same=True))
    bode = [p for p in _s1(content)["plots"] if p.title == "Frequency response"]
    assert len(bode) == 1
    assert "magnitude_slope_db_per_decade" in bode[0].caption
    assert "bandwidth_90deg_hz" in bode[0].caption


def test_two_responses_of_one_signal_drawn_apart(run_dir, tmp_path):
    """Two different responses of the same output are two plots with their own keys."""
    content = _edit(run_dir, tmp_path, lambda doc, d: _second_file(doc, d, same=False))
    bode = [p for p in _s1(content)["plots"] if p.title == "Frequency response"]
    assert len(bode) == 2 and len({p.key for p in bode}) == 2
    assert not any("The same response" in p.caption for p in bode)
