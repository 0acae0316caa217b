"""End to end: ``hilqual stimuli export DIR -k ...``, recordings made
by simulating the exported stimuli through a python-control model, ``hilqual run-suite --rig
traces:DIR``: the verdicts are those of the model's known metrics; a missing, a truncated
and a NaN-holding recording each give that experiment an error naming the file, and the
others run."""

import json
import re
import shutil

import control
import numpy as np
import pandas as pd
import pytest

from cli_runs import copy_catalogue, hilqual_cli, save_recording, sha256
from fmu_models import INERTIA, PRESSURE, SPEED
from hilqual.catalogue.loader import load_experiment
from hilqual.cli import main
from hilqual.qualify.figures import load_figures
from hilqual.rig import load_rig
from hilqual.traceio import read_trace
from hilqual.results import results_from_document
from known_metrics import DT, KNOWN_IDS, known_metrics, known_verdicts

PATTERN = "[SP]?-*"  # S1, S3, P4; not Z1
MAT_IDS = ("S3-speed-step",)  # saved as .mat, the others as CSV


def _response(channel, reference: np.ndarray) -> np.ndarray:
    """The model's output to ``reference``: control.forced_response of the sampled second
    order with delay (fmu_models.Channel.sampled), about the reference's first value (the
    rig starts there)."""
    t = np.arange(reference.size) * DT
    response = control.forced_response(channel.sampled(DT), T=t, U=reference - reference[0])
    return reference[0] + np.asarray(response.outputs)


def _column(name: str, stimulus: pd.DataFrame) -> np.ndarray:
    """One column the manifest asks for, as the known-answer rig would log it."""
    found = re.fullmatch(r"(ref_speed|ref_pressure|speed_meas|torque_cmd|pressure)_([ab])_\w+", name)
    if name == "time_s":
        return stimulus["time_s"].to_numpy()
    if found is None:
        raise KeyError(f"the model does not give {name!r}")
    signal, port = found.groups()
    if signal.startswith("ref_"):
        return stimulus[name].to_numpy()
    if signal == "pressure":
        return _response(PRESSURE, stimulus[f"ref_pressure_{port}_pa"].to_numpy())
    speed = _response(SPEED, stimulus[f"ref_speed_{port}_rad_s"].to_numpy())
    return speed if signal == "speed_meas" else INERTIA * np.gradient(speed, DT)


@pytest.fixture(scope="module")
def catalogue(tmp_path_factory, experiments_dir):
    return copy_catalogue(experiments_dir, tmp_path_factory.mktemp("recorded_catalogue"),
                          KNOWN_IDS + ("Z1-pressure-chirp-zero-flow",))


@pytest.fixture(scope="module")
def traces(tmp_path_factory, catalogue):
    """The trace folder: the exported stimuli and manifest, and the model's recordings of
    exactly the columns the manifest lists."""
    folder = tmp_path_factory.mktemp("traces")
    done = hilqual_cli("stimuli", "export", folder, "--catalogue", catalogue, "-k", PATTERN,
                       cwd=folder.parent)
    assert done.returncode == 0, done.stderr
    manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    assert [e["id"] for e in manifest["experiments"]] == list(KNOWN_IDS)
    for entry in manifest["experiments"]:
        stimulus = read_trace(folder / entry["stimulus"]["csv"])
        frame = pd.DataFrame({c: _column(c, stimulus) for c in entry["record"]["columns"]})
        suffix = ".mat" if entry["id"] in MAT_IDS else ".csv"
        save_recording(frame, folder / (entry["name"] + suffix))
    return folder


def _expected(catalogue, experiment_id):
    figures = load_figures()
    spec = load_experiment(catalogue / f"{experiment_id}.toml", figures=figures)
    return known_verdicts(spec, figures, known_metrics(spec, load_rig()["amplifier.torque_limit"]))


def _verdicts(entry):
    return [(c["figure"], c["metric"], c["verdict"]) for c in entry["criteria"]]


def test_recorded_runs_give_the_known_verdicts(traces, catalogue, tmp_path):
    done = hilqual_cli("run-suite", "--rig", f"traces:{traces}", "--catalogue", catalogue,
                       "-k", PATTERN, "--no-report", "--baseline", "none", "--out",
                       tmp_path / "run", cwd=tmp_path)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    document = json.loads((tmp_path / "run" / "results.json").read_text(encoding="utf-8"))
    assert document["seeds"] == [0]  # a recording is what it is: one seed
    rig = document["rig"]
    assert rig["adapter"] == "recorded" and rig["name"] == f"recorded runs from {traces}"
    files = {name: entry["file"] for name, entry in rig["traces"].items()}
    assert sorted(files) == sorted(KNOWN_IDS)
    assert files["S3-speed-step"].endswith(".mat")
    for name, entry in rig["traces"].items():
        assert entry["sha256"] == sha256(entry["file"]), name
    for entry in document["experiments"]:
        assert _verdicts(entry) == _expected(catalogue, entry["id"]), entry["id"]
        assert entry["health"]["verdict"] == "pass" and entry["error"] is None
    assert document["gate"]["verdict"] == "pass"


def _missing(path):
    path.unlink()


def _truncated(path):
    frame = read_trace(path)
    save_recording(frame.iloc[: len(frame) // 2], path)


def _nan(path):
    frame = read_trace(path)
    frame.loc[700:710, "pressure_a_pa"] = np.nan
    save_recording(frame, path)


@pytest.mark.parametrize("damaged, name, change, problem", [
    ("S1-speed-chirp", "S1-speed-chirp.csv", _missing, "no recording of S1-speed-chirp"),
    ("S3-speed-step", "S3-speed-step.mat", _truncated, r"truncated: ends at t = 1\.4\d* s"),
    ("P4-pressure-chirp-flow", "P4-pressure-chirp-flow.csv", _nan, "has 11 NaN"),
])
def test_a_bad_recording_is_that_experiments_error(traces, catalogue, tmp_path, monkeypatch,
                                                   capsys, damaged, name, change, problem):
    folder = tmp_path / "traces"
    shutil.copytree(traces, folder)
    change(folder / name)
    monkeypatch.chdir(tmp_path)
    code = main(["run-suite", "--rig", f"traces:{folder}", "--catalogue", str(catalogue), "-k",
                 PATTERN, "--no-report", "--baseline", "none", "--out", str(tmp_path / "run")])
    capsys.readouterr()
    assert code == 1  # the damaged experiment's H1 errs: a required verdict
    document = json.loads((tmp_path / "run" / "results.json").read_text(encoding="utf-8"))
    entries = {e["id"]: e for e in document["experiments"]}
    bad = entries.pop(damaged)
    assert bad["status"] == "error"
    assert str(folder / name) in bad["error"] and re.search(problem, bad["error"])
    assert {c["verdict"] for c in bad["criteria"]} == {"error"}
    assert bad["health"]["verdict"] == "error" and str(folder / name) in bad["health"]["reason"]
    assert {c.experiment for c in results_from_document(document).counted} == {damaged}
    for experiment_id, entry in entries.items():  # the others ran as before
        assert _verdicts(entry) == _expected(catalogue, experiment_id), experiment_id
        assert entry["health"]["verdict"] == "pass"
