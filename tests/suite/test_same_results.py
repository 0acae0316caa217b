"""``python -m hilqual.suite.same``: two runs' metrics and verdicts compared without tolerance."""

import json
import math
import subprocess
import sys

from suite_helpers import DATA

from hilqual.results import results_from_document
from hilqual.suite.same import differences, metric_values


def _same(*folders):
    return subprocess.run([sys.executable, "-m", "hilqual.suite.same", *map(str, folders)],
                          capture_output=True, text=True)


def test_two_runs_at_one_seed_are_the_same_and_a_last_bit_change_is_named(run_cli, tmp_path):
    args = ("run-suite", "--catalogue", DATA / "ok", "--baseline", "none", "--no-report",
            "--seed", "0")
    for name in ("a", "b"):
        assert run_cli(*args, "--out", tmp_path / name).returncode in (0, 1)
    same = _same(tmp_path / "a", tmp_path / "b")
    assert same.returncode == 0, same.stdout + same.stderr
    assert same.stdout.startswith("0 difference(s)")

    path = tmp_path / "b" / "results.json"
    document = json.loads(path.read_text())
    exp = document["experiments"][0]
    name, entry = next((n, e) for n, e in exp["metrics"].items()
                       if isinstance(e["per_seed"][0], float))
    entry["per_seed"][0] = math.nextafter(entry["per_seed"][0], math.inf)
    exp["criteria"][0]["seeds"][0]["verdict"] = "fail" if \
        exp["criteria"][0]["seeds"][0]["verdict"] != "fail" else "pass"
    path.write_text(json.dumps(document))
    changed = _same(tmp_path / "a", tmp_path / "b")
    assert changed.returncode == 1
    assert f"metric {exp['id']} | 0 | 0 | {name}:" in changed.stdout
    assert f"verdict {exp['id']} :: {exp['criteria'][0]['figure']}" in changed.stdout
    assert "2 difference(s)" in changed.stdout

    missing = _same(tmp_path / "a", tmp_path / "nothing")
    assert missing.returncode == 2 and "no results.json" in missing.stderr


def test_nan_and_not_computed_equal_themselves_and_other_seeds_are_no_comparison():
    def run(values, seeds=(0,)):
        return results_from_document({
            "schema": 3, "hilqual_version": "0", "run_id": "r", "started_at": "t",
            "seeds": list(seeds), "rig": {"name": "rig"}, "catalogue": {},
            "gate": {"verdict": "pass"}, "experiments": [{
                "id": "X", "status": "pass", "health": {"verdict": "pass", "outcome": "pass"},
                "metrics": {"m_s": {"kind": "mean", "per_seed": values}}}]})

    assert metric_values(run([[1.0, None]])) == {"X | 0 | 0 | m_s": 1.0, "X | 1 | 0 | m_s": None}
    assert differences(run([float("nan")]), run([float("nan")])) == []
    assert differences(run([None]), run([None])) == []
    assert differences(run([None]), run([0.0])) == ["metric X | 0 | 0 | m_s: None -> 0.0"]
    assert differences(run([1.0]), run([1.0, 1.0], seeds=(0, 1)))[0].startswith(
        "the runs have other seeds")
