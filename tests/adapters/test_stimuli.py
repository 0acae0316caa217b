"""hilqual stimuli export: command profiles (CSV, .mat) and the manifest of what to record."""

import hashlib
import json
import math

import numpy as np
import pytest
import scipy.io

from hilqual.adapters import export_stimuli, recorded_columns
from hilqual.cli import main
from hilqual.traceio import read_trace

NORMALIZED = 3000 * 2 * math.pi / 60  # [rad/s] normalized speed 1.0 (thesis Fig. 25 caption)


@pytest.fixture(scope="module")
def exported(tmp_path_factory, experiments_dir):
    folder = tmp_path_factory.mktemp("stimuli")
    manifest = export_stimuli(folder, catalogue_dir=experiments_dir, pattern="S3*")
    return folder, json.loads(manifest.read_text())


def test_step_stimulus_known_answer(exported, experiment):
    folder, _ = exported
    stimulus = read_trace(folder / "S3-speed-step.stimulus.csv")
    assert len(stimulus) == round(experiment("S3-speed-step").duration / 1e-3)
    assert stimulus.columns[0] == "time_s"
    np.testing.assert_allclose(np.diff(stimulus["time_s"]), 1e-3, rtol=1e-9)
    np.testing.assert_array_equal(stimulus["mode_a"], 2.0)  # speed
    np.testing.assert_allclose(stimulus["valve_cmd_v"], 9.0)
    before, after = stimulus["time_s"] < 1.0, stimulus["time_s"] >= 1.0
    np.testing.assert_allclose(stimulus.loc[before, "ref_a"], 0.0)
    np.testing.assert_allclose(stimulus.loc[after, "ref_a"], -0.1 * NORMALIZED)
    np.testing.assert_allclose(stimulus["ref_speed_a_rad_s"], stimulus["ref_a"])
    assert stimulus["ref_pressure_a_pa"].isna().all()
    np.testing.assert_allclose(stimulus["supply_flow_m3_s"], 0.0)  # S3: supply off


def test_mat_file_for_simulink(exported):
    folder, _ = exported
    csv = read_trace(folder / "S3-speed-step.stimulus.csv")
    mat = scipy.io.loadmat(folder / "S3-speed-step.stimulus.mat", simplify_cells=True)
    np.testing.assert_allclose(mat["time_s"], csv["time_s"])
    structure = mat["stimulus"]  # a From Workspace 'structure with time'
    np.testing.assert_allclose(structure["time"], csv["time_s"])
    labels = list(mat["stimulus_labels"])
    assert structure["signals"]["values"].shape == (len(csv), len(labels))
    assert structure["signals"]["dimensions"] == len(labels)
    np.testing.assert_allclose(structure["signals"]["values"][:, labels.index("ref_a")], csv["ref_a"])
    # hilqual's own reader reads the named vectors back
    np.testing.assert_allclose(read_trace(folder / "S3-speed-step.stimulus.mat")["valve_cmd_v"], 9.0)


def test_manifest_says_what_to_record(exported):
    folder, manifest = exported
    assert manifest["sample_rate_hz"] == 1000.0 and manifest["mode_codes"]["pressure"] == 3
    (entry,) = manifest["experiments"]
    assert entry["record"]["file"] == "S3-speed-step.csv"
    columns = entry["record"]["columns"]
    assert list(columns)[0] == "time_s"
    assert {"ref_speed_a_rad_s": "rad/s", "speed_meas_a_rad_s": "rad/s"}.items() <= columns.items()
    assert entry["setup"]["supply"] == "off" and entry["setup"]["ports"]["a"]["mode_code"] == 2
    assert entry["environment"] is None
    for suffix in ("csv", "mat"):
        data = (folder / entry["stimulus"][suffix]).read_bytes()
        assert entry["stimulus"][f"{suffix}_sha256"] == hashlib.sha256(data).hexdigest()


def test_environment_runs_on_the_target(tmp_path, experiments_dir):
    manifest = json.loads(export_stimuli(tmp_path, catalogue_dir=experiments_dir,
                                         pattern="B6*").read_text())
    names = [e["name"] for e in manifest["experiments"]]
    assert names == [f"B6-boom-stop-inertia_p{k}" for k in range(4)]  # one per sweep point
    entry = manifest["experiments"][0]
    env = entry["environment"]
    assert env["kind"] == "backhoe_boom" and env["runs_on"] == "target"
    assert "inertia" in env["parameters"] and env["parameters"]["inertia"]["si"] > 0
    assert entry["setup"]["ports"]["b"]["reference_from"] == "environment"
    assert entry["setup"]["ports"]["a"]["initial_pressure_pa"] > 1e6  # the boom held on the rod side
    assert "env_moment_arm_m" in entry["record"]["columns"]
    inertias = {e["environment"]["parameters"]["inertia"]["si"] for e in manifest["experiments"]}
    assert len(inertias) == 4
    stimulus = read_trace(tmp_path / "B6-boom-stop-inertia_p0.stimulus.csv")
    assert stimulus["ref_b"].isna().all()  # computed online by the environment


def test_recorded_columns_skip_derived_metrics(experiment):
    assert recorded_columns(experiment("R1-rig-facts")) == ("time_s",)
    columns = recorded_columns(experiment("S1-speed-chirp"))
    assert columns[0] == "time_s"
    assert {"ref_speed_a_rad_s", "speed_meas_a_rad_s", "torque_cmd_a_nm"} <= set(columns)


def test_cli(tmp_path, capsys):
    assert main(["stimuli", "export", str(tmp_path / "out"), "-k", "S1"]) == 0
    assert "S1-speed-chirp: S1-speed-chirp.stimulus.csv" in capsys.readouterr().out
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "S1-speed-chirp.stimulus.csv", "S1-speed-chirp.stimulus.mat", "manifest.json"]


def test_cli_bad_input_writes_nothing(tmp_path, capsys):
    assert main(["stimuli", "export", str(tmp_path / "out"), "-k", "no-such"]) == 2
    assert "no experiment matches 'no-such'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
    broken = tmp_path / "catalogue"
    broken.mkdir()
    (broken / "X1-bad.toml").write_text('id = "X1-bad"\nduration = "ten seconds"\n')
    assert main(["stimuli", "export", str(tmp_path / "out2"), "--catalogue", str(broken)]) == 2
    assert "X1-bad.toml" in capsys.readouterr().err
    assert not (tmp_path / "out2").exists()
