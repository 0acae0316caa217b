"""Trend plots from the suite runner's history.sqlite, and graceful degradation without it."""

import json
import sqlite3

from demo_run import write_demo_run

from hilqual.report import build_reports
from hilqual.report.content import build_content
from hilqual.report.run import read_history
from hilqual.results import results_from_document
from hilqual.store import record_run


def _history(run_dir, runs=3):
    document = json.loads((run_dir / "results.json").read_text())
    path = run_dir.parent / "history.sqlite"
    for n in range(runs):
        doc = json.loads(json.dumps(document))
        doc["run_id"] = document["run_id"] if n == runs - 1 else f"older-{n}"
        doc["started_at"] = f"2026-12-1{n}T00:00:00+00:00"
        for exp in doc["experiments"]:
            for entry in exp["metrics"].values():
                scale = 1 + 0.05 * n
                if isinstance(entry["value"], float):
                    entry["value"] *= scale
                entry["per_seed"] = [v * scale if isinstance(v, float) else v
                                     for v in entry.get("per_seed", [entry["value"]])]
        record_run(path, results_from_document(doc), finished_at=doc["started_at"],
                   exit_code=1)
    return path


def test_trends_from_the_runner_history(tmp_path):
    run_dir = write_demo_run(tmp_path / "reports" / "run")
    _history(run_dir)
    history = read_history(run_dir)
    assert history.message == "" and history.frame["run"].nunique() == 3
    content = build_content(run_dir)
    assert content.trends["runs"] == 3
    assert content.trends["plots"], content.trends["message"]
    build_reports(run_dir)
    html = (run_dir / "report.html").read_text(encoding="utf-8")
    assert "3 run(s) in" in html and "Trends over the runs" in html


def test_no_history(tmp_path):
    run_dir = write_demo_run(tmp_path / "run")
    content = build_content(run_dir)
    assert not content.trends["plots"]
    assert "no history.sqlite" in content.trends["message"]


def test_history_of_another_schema(tmp_path):
    run_dir = write_demo_run(tmp_path / "run")
    con = sqlite3.connect(run_dir.parent / "history.sqlite")
    con.execute("CREATE TABLE something (a, b)")
    con.commit()
    con.close()
    content = build_content(run_dir)
    assert "no metric table" in content.trends["message"]
    build_reports(run_dir, pdf=False)
    assert "no metric table" in (run_dir / "report.html").read_text(encoding="utf-8")


def test_corrupt_history(tmp_path):
    run_dir = write_demo_run(tmp_path / "run")
    (run_dir.parent / "history.sqlite").write_bytes(b"not a database at all" * 100)
    assert "not readable" in read_history(run_dir).message
