"""A deliberately worse rig fails the gate against the baseline, naming the regressed metrics.

The baseline is the last accepted *full* run with the same catalogue, rig file and seeds: a
partial run (-k) or a --set run never becomes one, and every run says which baseline it used.
"""

import json
import shutil
import sqlite3

import pytest

from suite_helpers import DATA, hilqual

WORSE = ("--set", "amplifier.torque_limit=9.75 N*m")


@pytest.fixture
def accepted(built_once, tmp_path):
    """The test's folder holding a full run of DATA/ok, ``run-suite --catalogue DATA/ok --out
    base --no-report`` run there: ``base/`` and the history (``reports/``).  The run is made
    once per session and copied into each test's folder; returns its exit code and output."""
    def build(folder):
        done = hilqual("run-suite", "--catalogue", DATA / "ok", "--out", "base", "--no-report",
                       cwd=folder)
        (folder / "base.json").write_text(json.dumps(
            {"returncode": done.returncode, "stdout": done.stdout, "stderr": done.stderr}))

    shutil.copytree(built_once("suite-regression-accepted", build), tmp_path, dirs_exist_ok=True)
    return json.loads((tmp_path / "base.json").read_text())


def _run_id(tmp_path, name):
    return json.loads((tmp_path / name / "results.json").read_text())["run_id"]


def test_halved_torque_limit_regresses_against_the_last_accepted_run(accepted, run_cli, tmp_path):
    assert accepted["returncode"] == 0, accepted["stdout"] + accepted["stderr"]
    assert "baseline: none" in accepted["stdout"]
    worse = run_cli("run-suite", "--catalogue", DATA / "ok", "--out", tmp_path / "worse",
                    "--no-report", *WORSE)
    assert worse.returncode == 1, worse.stdout + worse.stderr
    assert "REGRESSED K3-speed-chirp-short torque_share_at_bandwidth_pct" in worse.stdout
    assert f"baseline: {_run_id(tmp_path, 'base')}" in worse.stdout
    document = json.loads((tmp_path / "worse" / "results.json").read_text())
    named = {r["metric"] for r in document["gate"]["regressions"]}
    assert "torque_share_at_bandwidth_pct" in named
    assert document["gate"]["baseline"]["run_id"] == _run_id(tmp_path, "base")
    assert document["rig"]["overrides"] == {"amplifier.torque_limit": "9.75 N*m"}


def test_a_partial_run_is_never_the_baseline(accepted, run_cli, tmp_path):
    """Full run (``base``), then a partial run (-k S3), then a full run that regresses K3's
    experiment: the regression is found against the full run, not hidden by the partial one."""
    common = ("run-suite", "--catalogue", DATA / "ok", "--no-report")
    assert accepted["returncode"] == 0
    partial = run_cli(*common, "-k", "S3", "--out", tmp_path / "partial")
    assert partial.returncode == 0, partial.stdout + partial.stderr
    assert f"baseline: {_run_id(tmp_path, 'base')}" in partial.stdout
    worse = run_cli(*common, *WORSE, "--out", tmp_path / "worse")
    assert worse.returncode == 1, worse.stdout + worse.stderr
    assert "REGRESSED K3-speed-chirp-short" in worse.stdout
    assert f"baseline: {_run_id(tmp_path, 'base')}" in worse.stdout
    history = sqlite3.connect(tmp_path / "reports" / "history.sqlite")
    partial_flags = dict(history.execute("SELECT run_id, partial FROM runs"))
    assert partial_flags[_run_id(tmp_path, "partial")] == 1
    assert partial_flags[_run_id(tmp_path, "base")] == 0


def test_other_seeds_have_another_baseline(accepted, run_cli, tmp_path):
    common = ("run-suite", "--catalogue", DATA / "ok", "--no-report")
    assert accepted["returncode"] == 0
    other = run_cli(*common, "--seeds", "2", *WORSE, "--out", tmp_path / "two")
    assert "baseline: none" in other.stdout and "REGRESSED" not in other.stdout


def test_baseline_file_and_none(accepted, run_cli, tmp_path):
    args = ("run-suite", "--catalogue", DATA / "ok", "--no-report", *WORSE)
    against_file = run_cli(*args, "--out", tmp_path / "f", "--baseline",
                           tmp_path / "base" / "results.json")
    assert against_file.returncode == 1 and "REGRESSED" in against_file.stdout
    assert "baseline: " + _run_id(tmp_path, "base") in against_file.stdout
    unchecked = run_cli(*args, "--out", tmp_path / "n", "--baseline", "none")
    assert "REGRESSED" not in unchecked.stdout
