"""End to end: Parquet traces, ``hilqual approve`` keeping the approved traces, and a model
change that moves a trace failing the gate as a tube regression (experiment, signal, time)."""

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from suite_helpers import DATA, hilqual

from hilqual.results import load_results
from hilqual.tracefile import read_trace_file, trace_file_metadata

REPO = Path(__file__).resolve().parents[2]
MOVE = ("--set", "speed_controller.kp=0.45 N*m*s/rad")   # 10 % less speed-loop gain


@pytest.fixture(scope="module")
def approved(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tubes")
    ran = hilqual("run-suite", "--catalogue", DATA / "ok", "--out", tmp / "run", "--no-report",
                  "--approved", tmp / "approved", cwd=tmp)
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "trace baselines: none compared" in ran.stdout
    done = hilqual("approve", tmp / "run", "--approved", tmp / "approved", cwd=tmp)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "new trace baseline S3-speed-step-short S3-speed-step-short pressure_a_pa" \
        in done.stdout
    return tmp


def _run(tmp, name, *args):
    return hilqual("run-suite", "--catalogue", DATA / "ok", "--out", tmp / name, "--no-report",
                   "--approved", tmp / "approved", "--baseline", "none", *args, cwd=tmp)


def test_traces_are_parquet_with_their_units_and_run(approved):
    results = load_results(approved / "run")
    entry = results.experiment("S3-speed-step-short")
    assert entry.trace == "traces/S3-speed-step-short.parquet"
    meta = trace_file_metadata(approved / "run" / entry.trace)
    assert meta["units"]["pressure_a_pa"] == "Pa" and meta["units"]["time_s"] == "s"
    assert meta["identity"]["run_id"] == results.run_id
    assert meta["identity"]["experiment"] == "S3-speed-step-short"
    assert meta["identity"]["seed"] == 0 and meta["identity"]["quiet"] is False
    assert entry.trace_baseline["signals"] == ["pressure_a_pa", "pressure_b_pa",
                                                  "speed_meas_a_rad_s", "speed_meas_b_rad_s"]


def test_approve_keeps_the_compared_columns_compactly(approved):
    folder = approved / "approved" / "gatech-2005"
    assert sorted(p.name for p in folder.iterdir()) == ["K3-speed-chirp-short.parquet",
                                                        "S3-speed-step-short.parquet"]
    run = read_trace_file(approved / "run" / "traces" / "S3-speed-step-short.parquet")
    kept = read_trace_file(folder / "S3-speed-step-short.parquet")
    assert list(kept.columns) == ["time_s", "pressure_a_pa", "pressure_b_pa",
                                  "speed_meas_a_rad_s", "speed_meas_b_rad_s"]
    for column in kept.columns[1:]:
        assert np.array_equal(kept[column], run[column].astype(np.float32).astype(float))
    listed = json.loads((approved / "approved" / "gatech-2005.json").read_text())["traces"]
    assert listed["S3-speed-step-short"]["float32"] == list(kept.columns[1:])
    assert len(listed["S3-speed-step-short"]["sha256"]) == 64


def test_the_same_run_again_is_identical_and_passes(approved):
    again = _run(approved, "again")
    assert again.returncode == 0, again.stdout + again.stderr
    assert re.search(r"trace baselines: 8 signals compared with .*, 0 out of their tubes",
                     " ".join(again.stdout.split()))  # the summary's lines wrap at 100 columns
    check = hilqual("approve", approved / "again", "--check", "--approved",
                    approved / "approved", cwd=approved)
    assert check.returncode == 0 and "MATCH" in check.stdout, check.stdout + check.stderr


def test_a_model_change_that_moves_a_trace_fails_the_gate_naming_signal_and_time(approved):
    moved = _run(approved, "moved", *MOVE)
    assert moved.returncode == 1, moved.stdout + moved.stderr
    said = " ".join(moved.stdout.split())  # the summary's lines wrap at 100 columns
    assert ("REGRESSED TRACE S3-speed-step-short S3-speed-step-short speed_meas_a_rad_s: "
            "leaves its tube at t = 1.0") in said
    assert "0 required verdicts counted, 0 regressions, 2 traces out of their tubes" in said
    results = load_results(approved / "moved")
    left = results.trace_regressions
    assert {(r["experiment"], r["signal"]) for r in left} == {
        ("S3-speed-step-short", "speed_meas_a_rad_s"), ("K3-speed-chirp-short",
                                                        "speed_meas_a_rad_s")}
    step = next(r for r in left if r["experiment"] == "S3-speed-step-short")
    assert 1.0 < step["first_exit_s"] < 1.1 and step["n_outside"] > 0
    assert results.gate.verdict == "fail" and results.gate.exit_code == 1
    cases = ET.parse(approved / "moved" / "junit.xml").getroot().iter("testcase")
    failed = {c.get("name") for c in cases if c.find("failure") is not None}
    assert "S3-speed-step-short: speed_meas_a_rad_s [tube]" in failed
    check = hilqual("approve", approved / "moved", "--check", "--approved",
                    approved / "approved", cwd=approved)
    assert check.returncode == 1
    assert "trace left its tube: S3-speed-step-short S3-speed-step-short speed_meas_a_rad_s" \
        in check.stdout
    skipped = _run(approved, "skipped", *MOVE, "--no-trace-baseline")
    assert skipped.returncode == 0, skipped.stdout + skipped.stderr
    assert "trace baselines: not compared" in skipped.stdout


def test_approving_a_changed_model_lists_the_traces_it_accepts(approved, tmp_path):
    rig = tmp_path / "gatech-2005.toml"
    text = (REPO / "reference_data" / "rigs" / "gatech-2005.toml").read_text()
    rig.write_text(text.replace('kp = { value = "0.5 N*m*s/rad"', 'kp = { value = "0.45 N*m*s/rad"'))
    folder = tmp_path / "approved"
    folder.mkdir()
    for path in (approved / "approved").rglob("*"):
        target = folder / path.relative_to(approved / "approved")
        target.parent.mkdir(parents=True, exist_ok=True)
        if path.is_file():
            target.write_bytes(path.read_bytes())
    ran = hilqual("run-suite", "--catalogue", DATA / "ok", "--rig", rig, "--out",
                  tmp_path / "run", "--no-report", "--approved", folder, "--baseline", "none",
                  cwd=tmp_path)
    assert ran.returncode == 1, ran.stdout + ran.stderr
    done = hilqual("approve", tmp_path / "run", "--approved", folder, cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    assert ("accepting trace S3-speed-step-short S3-speed-step-short speed_meas_a_rad_s: "
            "leaves its tube at t = 1.0") in done.stdout
    again = hilqual("run-suite", "--catalogue", DATA / "ok", "--rig", rig, "--out",
                    tmp_path / "again", "--no-report", "--approved", folder, "--baseline",
                    "none", cwd=tmp_path)
    assert again.returncode == 0, again.stdout + again.stderr


def test_csv_traces_on_request(approved):
    ran = _run(approved, "csv", "--trace-format", "csv", "-k", "S3")
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert (approved / "csv" / "traces" / "S3-speed-step-short.csv").is_file()
    assert not list((approved / "csv" / "traces").glob("*.parquet"))
