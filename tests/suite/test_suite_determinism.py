"""Same seed → identical results.json metrics; ``--jobs 2`` gives what ``--jobs 1`` gives."""

import json

from suite_helpers import DATA


def _metrics(path):
    document = json.loads(path.read_text())
    return {e["id"]: (e["metrics"], [(c["figure"], c["metric"], c["seeds"], c["verdict"])
                                     for c in e["criteria"]])
            for e in document["experiments"]}


def test_same_seed_same_metrics_and_jobs_do_not_change_results(run_cli, tmp_path):
    args = ("run-suite", "-k", "B6", "--baseline", "none", "--no-report")
    one = run_cli(*args, "--out", tmp_path / "a", "--jobs", "1", "--seed", "3")
    again = run_cli(*args, "--out", tmp_path / "b", "--jobs", "1", "--seed", "3")
    two = run_cli(*args, "--out", tmp_path / "c", "--jobs", "2", "--seed", "3")
    for result in (one, again, two):
        assert result.returncode in (0, 1), result.stderr
    first = _metrics(tmp_path / "a" / "results.json")
    assert first == _metrics(tmp_path / "b" / "results.json")
    assert first == _metrics(tmp_path / "c" / "results.json")


def test_another_seed_changes_the_noise(run_cli, tmp_path):
    args = ("run-suite", "--catalogue", DATA / "ok", "--baseline", "none", "--no-report")
    run_cli(*args, "--out", tmp_path / "a", "--seed", "0")
    run_cli(*args, "--out", tmp_path / "b", "--seed", "1")
    assert _metrics(tmp_path / "a" / "results.json") != _metrics(tmp_path / "b" / "results.json")
