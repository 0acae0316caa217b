"""The real-backhoe part of the report shows the run's records: feature verdicts, refused
reference traces, and the comparisons with the trace drawn at the recorded shift."""

import json
import shutil

import pandas as pd
from demo_run import write_demo_run

from hilqual.qualify.comparison import REFERENCE_TRACES, reference_comparisons
from hilqual.report import build_reports
from hilqual.report.content import build_content


def test_refused_references_shown_and_the_rest_rendered(tmp_path):
    folder = tmp_path / "refs"
    folder.mkdir()
    for name in ("synthetic_fig57_raise_lower.csv",
                 "synthetic_fig57_raise_lower.provenance.toml"):
        shutil.copy(REFERENCE_TRACES / name, folder / name)
    shutil.copy(folder / "synthetic_fig57_raise_lower.csv", folder / "synthetic_orphan.csv")
    run_dir = write_demo_run(tmp_path / "run")
    doc = json.loads((run_dir / "results.json").read_text())
    frames = {e["id"]: pd.read_csv(run_dir / e["trace"]) for e in doc["experiments"]
              if e.get("trace") and (run_dir / e["trace"]).is_file()}
    doc["reference_comparisons"] = json.loads(json.dumps(
        reference_comparisons(doc["experiments"], frames.get, folder), allow_nan=True)
        .replace("NaN", "null"))
    (run_dir / "results.json").write_text(json.dumps(doc))
    build_reports(run_dir, pdf=False)
    html = (run_dir / "report.html").read_text(encoding="utf-8").replace("<wbr>", "")
    assert "reference synthetic_orphan refused" in html and "no provenance sidecar" in html
    assert "B3-backhoe-raise-lower against synthetic_fig57_raise_lower (synthetic)" in html
    assert "This reference is SYNTHETIC" in html
    content = build_content(run_dir)
    comparison = content.backhoe["comparisons"][0]
    assert comparison["plots"] and comparison["rows"][0]["shift"].endswith(" s")
    assert comparison["rows"][0]["rms"].endswith(" psi")


def test_feature_verdicts_are_the_records(rendered_run):
    content = build_content(rendered_run)
    rows = {r["feature"]: r for r in content.backhoe["features"]}
    assert rows["cap_never_above_500"]["verdict"] == "fail"
    assert rows["cap_never_above_500"]["measured"] == "610 psi"
    assert rows["cap_never_above_500"]["band"] == "≤ 500 psi"
    assert rows["stop_oscillation_4_7_hz"]["experiment"] == "B6-boom-stop-inertia"
    sweep = content.sweeps[0]
    assert any("real backhoe 4.7 Hz" in p.caption for p in sweep["plots"])
