"""Recorded runs: stimuli exported, 'recorded' through a python-control model, read back."""

import json

import control
import numpy as np
import pandas as pd
import pytest

from cli_runs import copy_catalogue, save_recording, sha256
from fmu_models import INERTIA, PRESSURE, SPEED, analytic_bandwidth_hz, analytic_settling_time_s
from hilqual.adapters import (RecordedAdapter, RigAdapter, TraceFolderError, export_stimuli,
                              make_adapter, rig_view)
from hilqual.errors import TraceError
from hilqual.qualify.measure import measure
from hilqual.catalogue.scenario import build_scenario
from hilqual.traceio import read_trace

DT = 1e-3  # [s] 1 kHz recordings (thesis p. 57)
IDS = ("S1-speed-chirp", "S3-speed-step", "P4-pressure-chirp-flow")
MODEL = {"S1-speed-chirp": ("speed", SPEED), "S3-speed-step": ("speed", SPEED),
         "P4-pressure-chirp-flow": ("pressure", PRESSURE)}


def _model_response(stimulus: pd.DataFrame, channel) -> np.ndarray:
    """The rig model's output to port A's reference: control.forced_response of the sampled
    second order with delay, about the reference's first value (the rig starts there)."""
    t = stimulus["time_s"].to_numpy()
    u = stimulus["ref_a"].to_numpy()
    response = control.forced_response(channel.sampled(DT), T=t, U=u - u[0])
    return u[0] + np.asarray(response.outputs)


def _recording(experiment_id: str, stimulus: pd.DataFrame) -> pd.DataFrame:
    """What the lab would save: the manifest's columns of port A."""
    kind, channel = MODEL[experiment_id]
    y = _model_response(stimulus, channel)
    if kind == "speed":
        return pd.DataFrame({"time_s": stimulus["time_s"], "ref_speed_a_rad_s": stimulus["ref_a"],
                             "speed_meas_a_rad_s": y,
                             "torque_cmd_a_nm": INERTIA * np.gradient(y, DT)})
    return pd.DataFrame({"time_s": stimulus["time_s"], "ref_pressure_a_pa": stimulus["ref_a"],
                         "pressure_a_pa": y})


@pytest.fixture(scope="module")
def catalogue(tmp_path_factory, experiments_dir):
    return copy_catalogue(experiments_dir, tmp_path_factory.mktemp("catalogue"), IDS)


@pytest.fixture()
def recorded(tmp_path, catalogue):
    """A trace folder: exported stimuli, S1 recorded as Parquet, S3 as .mat, P4 as CSV."""
    export_stimuli(tmp_path, catalogue_dir=catalogue)
    recordings = {}
    for experiment_id in IDS:
        stimulus = read_trace(tmp_path / f"{experiment_id}.stimulus.csv")
        recordings[experiment_id] = _recording(experiment_id, stimulus)
        suffix = {"S3": ".mat", "S1": ".parquet"}.get(experiment_id[:2], ".csv")
        save_recording(recordings[experiment_id], tmp_path / f"{experiment_id}{suffix}")
    return tmp_path, recordings


def _run(adapter, experiment, experiment_id):
    spec = experiment(experiment_id)
    trace = adapter.run(experiment_id, build_scenario(spec, adapter.parameters), seed=0)
    return trace, measure(spec, trace, rig_view(adapter))


def test_recorded_metrics_are_the_models(recorded, experiment):
    folder, recordings = recorded
    adapter = make_adapter(f"traces:{folder}")
    assert isinstance(adapter, RigAdapter) and adapter.kind == "recorded"
    for experiment_id in IDS:
        trace, metrics = _run(adapter, experiment, experiment_id)
        direct = measure(experiment(experiment_id), recordings[experiment_id], rig_view(adapter))
        for name, value in direct.items():
            # the CSV keeps 12 significant digits: the same metrics to far below any band
            np.testing.assert_allclose(metrics[name].value, value.value, rtol=1e-6, err_msg=name)
        assert trace.attrs["trace_sha256"] == sha256(trace.attrs["trace_file"])
    _, s1 = _run(adapter, experiment, "S1-speed-chirp")
    np.testing.assert_allclose(s1["bandwidth_90deg_hz"].value, analytic_bandwidth_hz(SPEED, DT), rtol=0.03)
    _, p4 = _run(adapter, experiment, "P4-pressure-chirp-flow")
    np.testing.assert_allclose(p4["bandwidth_90deg_hz"].value, analytic_bandwidth_hz(PRESSURE, DT), rtol=0.03)
    _, s3 = _run(adapter, experiment, "S3-speed-step")
    np.testing.assert_allclose(s3["settling_time_s"].value, analytic_settling_time_s(SPEED, 0.05), atol=DT)
    np.testing.assert_allclose(s3["delay_s"].value, SPEED.delay_s + DT, atol=0.5 * DT)


def test_describe_hashes_every_trace(recorded):
    folder, _ = recorded
    info = RecordedAdapter(folder).describe()
    assert info["name"] == f"recorded runs from {folder}"
    assert sorted(info["traces"]) == sorted(IDS)  # stimulus files are not recordings
    for entry in info["traces"].values():
        assert entry["sha256"] == sha256(entry["file"])


def _damage(folder, experiment_id, change):
    path = folder / f"{experiment_id}.csv"
    frame = change(pd.read_csv(path))
    frame.to_csv(path, index=False)
    return path


def _truncate(frame):
    return frame.iloc[: len(frame) // 2]


def _nan_pressure(frame):
    frame.loc[700:710, "pressure_a_pa"] = np.nan
    return frame


def _swap_time(frame):
    frame.loc[[10, 11], "time_s"] = frame.loc[[11, 10], "time_s"].to_numpy()
    return frame


def _slow(frame):
    frame["time_s"] *= 2.0
    return frame


def _late(frame):
    frame["time_s"] += 1.0
    return frame


@pytest.mark.parametrize("change, problem", [
    (_truncate, r"truncated: ends at t = \d+\.\d+ s, the experiment lasts"),
    (_nan_pressure, "key 'pressure_a_pa': has 11 NaN"),
    (_swap_time, "not monotonic"),
    (_slow, "sampled every 2 ms"),
    (_late, "starts at t = 1 s"),
])
def test_bad_recording_names_the_file(recorded, experiment, change, problem):
    folder, _ = recorded
    path = _damage(folder, "P4-pressure-chirp-flow", change)
    adapter = RecordedAdapter(folder)
    with pytest.raises(TraceError, match=problem) as caught:
        _run(adapter, experiment, "P4-pressure-chirp-flow")
    assert caught.value.file == str(path)
    _run(adapter, experiment, "S1-speed-chirp")  # the others still run


def test_missing_and_ambiguous_recordings(recorded, experiment):
    folder, recordings = recorded
    (folder / "P4-pressure-chirp-flow.csv").unlink()
    save_recording(recordings["S1-speed-chirp"], folder / "S1-speed-chirp.mat")
    adapter = RecordedAdapter(folder)
    with pytest.raises(TraceError, match="no recording of P4-pressure-chirp-flow") as caught:
        _run(adapter, experiment, "P4-pressure-chirp-flow")
    assert caught.value.file == str(folder / "P4-pressure-chirp-flow.csv")
    with pytest.raises(TraceError, match="two recordings"):
        _run(adapter, experiment, "S1-speed-chirp")
    _run(adapter, experiment, "S3-speed-step")


def test_units_the_manifest_states(recorded, experiment):
    """The lab saved P4's pressures in psi and said so in the manifest."""
    folder, recordings = recorded
    manifest = json.loads((folder / "manifest.json").read_text())
    entry = next(e for e in manifest["experiments"] if e["id"] == "P4-pressure-chirp-flow")
    entry["record"]["columns"]["pressure_a_pa"] = "psi"
    (folder / "manifest.json").write_text(json.dumps(manifest))
    frame = recordings["P4-pressure-chirp-flow"].copy()
    frame["pressure_a_pa"] /= 6894.757293168361  # Pa per psi
    save_recording(frame, folder / "P4-pressure-chirp-flow.csv")
    trace, _ = _run(RecordedAdapter(folder), experiment, "P4-pressure-chirp-flow")
    np.testing.assert_allclose(trace["pressure_a_pa"], recordings["P4-pressure-chirp-flow"]["pressure_a_pa"],
                               rtol=1e-9)


def test_commands_filled_from_the_stimulus(recorded, experiment):
    """A recording of the outputs only: the references are the stimulus the target replayed."""
    folder, recordings = recorded
    frame = recordings["S3-speed-step"].drop(columns=["ref_speed_a_rad_s"])
    (folder / "S3-speed-step.mat").unlink()
    save_recording(frame, folder / "S3-speed-step.csv")
    trace, metrics = _run(RecordedAdapter(folder), experiment, "S3-speed-step")
    assert "ref_speed_a_rad_s" in trace.attrs["from_stimulus"]
    np.testing.assert_allclose(trace["ref_speed_a_rad_s"], recordings["S3-speed-step"]["ref_speed_a_rad_s"])
    np.testing.assert_allclose(metrics["settling_time_s"].value, analytic_settling_time_s(SPEED, 0.05), atol=DT)


def test_bad_trace_folders(tmp_path):
    with pytest.raises(TraceFolderError, match="no such trace folder"):
        make_adapter(f"traces:{tmp_path / 'absent'}")
    (tmp_path / "S3-speed-step.stimulus.csv").write_text("time_s\n0\n")
    with pytest.raises(TraceFolderError, match="no recordings in the trace folder"):
        RecordedAdapter(tmp_path)
    (tmp_path / "S3-speed-step.csv").write_text("time_s\n0\n")
    (tmp_path / "manifest.json").write_text("{not json")
    with pytest.raises(TraceFolderError, match="cannot read the manifest") as caught:
        RecordedAdapter(tmp_path)
    assert caught.value.file == str(tmp_path / "manifest.json")
    with pytest.raises(Exception, match="traces: needs a folder"):
        make_adapter("traces:")
