"""End to end: ``hilqual run-suite`` exit codes 0/1, results.json, junit.xml, history."""

import json
import sqlite3
import xml.etree.ElementTree as ET

from suite_helpers import DATA

from hilqual.results import load_results
from hilqual.tracefile import trace_file_columns


def test_exit_0_when_every_required_verdict_passes(run_cli, tmp_path):
    out = tmp_path / "run"
    result = run_cli("run-suite", "--catalogue", DATA / "ok", "--out", out, "--baseline", "none")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "gate: PASS" in result.stdout
    document = json.loads((out / "results.json").read_text())
    assert set(document) >= {"schema", "hilqual_version", "run_id", "started_at", "seeds",
                             "rig", "catalogue", "gate", "experiments"}
    assert document["schema"] == 3 and set(document["rig"]) >= {"name", "sha256", "parameters"}
    results = load_results(out)
    assert results.seeds == [0, 1, 2]  # the default: three seeds
    assert results.gate.verdict == "pass" and results.gate.exit_code == 0
    exp = results.experiments[0]
    assert set(document["experiments"][0]) >= {"id", "title", "figures", "status", "error",
                                               "wall_s", "metrics", "criteria", "traces",
                                               "health", "expected_unfit"}
    assert exp.metrics["bandwidth_90deg_hz"].unit == "Hz"
    assert len(exp.metrics["bandwidth_90deg_hz"].per_seed) == 3
    criterion = exp.criteria[0]
    assert set(document["experiments"][0]["criteria"][0]) >= {
        "figure", "metric", "kind", "expected", "verdict", "reason", "provenance", "seeds"}
    assert [s.seed for s in criterion.seeds] == [0, 1, 2] and criterion.passed_seeds == "3/3"
    assert exp.health.verdict == "pass"
    assert trace_file_columns(out / exp.trace)[0] == "time_s"
    suites = ET.parse(out / "junit.xml").getroot()
    n_criteria = sum(len(e["criteria"]) for e in document["experiments"])
    assert len(suites.findall(".//testcase")) == n_criteria + len(document["experiments"])  # + H1
    history = sqlite3.connect(tmp_path / "reports" / "history.sqlite")
    assert history.execute("SELECT count(*) FROM runs").fetchone()[0] == 1
    n_metrics = sum(len(e["metrics"]) for e in document["experiments"])
    assert history.execute("SELECT count(*) FROM metrics").fetchone()[0] == 3 * n_metrics


def test_exit_1_when_a_required_verdict_fails(run_cli, tmp_path):
    result = run_cli("run-suite", "--catalogue", DATA / "fail", "--out", tmp_path / "run")
    assert result.returncode == 1, result.stdout + result.stderr
    # 2500 psi is beyond the motor: the stair is not holdable (Q1 reports it, counts nothing:
    # error), and the torque sits at its limit (H1 saturation)
    assert "REQUIRED ERROR Q1-unreachable-pressure Q1:steady_state_error_pct" in result.stdout
    assert "REQUIRED FAIL Q1-unreachable-pressure H1:whole_record_health" in result.stdout
    junit = ET.parse(tmp_path / "run" / "junit.xml").getroot()
    results = load_results(tmp_path / "run")
    checks = {p["check"] for p in results.experiments[0].health.problems}
    assert "saturation" in checks
    # junit agrees with the gate: as many failing cases as verdicts the gate counted
    assert int(junit.get("failures")) == len(results.counted) == 2


def test_run_command_and_list_and_history(run_cli, tmp_path):
    listed = run_cli("list", "--json")
    assert listed.returncode == 0
    ids = [e["id"] for e in json.loads(listed.stdout)]
    assert "S1-speed-chirp" in ids and "B6-boom-stop-inertia" in ids
    ran = run_cli("run", "S3-speed-step", "--out", tmp_path / "one", "--no-report")
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "baseline: none" in ran.stdout
    assert "S4" in ran.stdout and "delay_s" in ran.stdout
    assert not (tmp_path / "reports" / "history.sqlite").exists()  # run does not record
    run_cli("run-suite", "--catalogue", DATA / "ok", "--out", tmp_path / "r", "--no-report")
    history = run_cli("history", "--metric", "bandwidth_90deg_hz")
    assert history.returncode == 0 and "K3-speed-chirp-short" in history.stdout


def test_summary_lists_every_figure_of_the_bundled_catalogue(run_cli, tmp_path):
    result = run_cli("run-suite", "--jobs", "2", "--no-report", "--out", tmp_path / "all",
                     "--baseline", "none", "--seed", "0")   # one seed lists every figure
    assert result.returncode in (0, 1), result.stderr
    table_figures = {line.split()[0] for line in result.stdout.splitlines() if line.strip()}
    expected = {f"P{i}" for i in range(1, 7)} | {f"Z{i}" for i in range(1, 5)} | \
        {f"S{i}" for i in range(1, 5)} | {"F1"} | {f"C{i}" for i in range(1, 6)} | \
        {f"B{i}" for i in range(1, 7)}
    assert expected <= table_figures
    b6 = load_results(tmp_path / "all").experiment("B6-boom-stop-inertia")
    assert len(b6.metrics["frequency_hz"].value) == 4
