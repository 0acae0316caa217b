"""The report's "Trace baselines" section: every compared signal listed, each trace that moved
drawn against its approved trace with the tube and the first exit, read from what the run
recorded (no comparison is made again), and the section's text escaped."""

import json

import numpy as np
import pandas as pd
import pytest
from demo_run import write_demo_run

from hilqual.baselines.compare import compare_trace
from hilqual.baselines.tolerances import default_spec
from hilqual.report import build_reports
from hilqual.report.content import build_content
from hilqual.report.figures import build_figure
from hilqual.tracefile import write_trace_file


@pytest.fixture(scope="module")
def tubed_run(tmp_path_factory):
    """The demo run with S1's trace compared against an approved copy 30 ms late."""
    tmp = tmp_path_factory.mktemp("tubes")
    run_dir = write_demo_run(tmp / "run")
    results = json.loads((run_dir / "results.json").read_text())
    s1 = next(e for e in results["experiments"] if e["id"] == "S1-speed-chirp")
    trace = pd.read_csv(run_dir / s1["trace"])
    late = trace.copy()
    late["speed_meas_a_rad_s"] = np.interp(trace["time_s"] - 0.03, trace["time_s"],
                                           trace["speed_meas_a_rad_s"])
    approved = write_trace_file(late, tmp / "approved" / "S1-speed-chirp.parquet")
    entries = compare_trace(run_dir / s1["trace"], approved, default_spec())
    entries.append({"trace": "S1-speed-chirp", "signal": "pressure_b_pa<script>",
                    "status": "not compared", "reason": "no column <b>here</b>",
                    "reference": None})
    s1["trace_comparisons"] = entries
    failed = [{"experiment": "S1-speed-chirp", **e} for e in entries if e["status"] == "fail"]
    results["gate"]["trace_baseline"] = {"folder": str(tmp / "approved"), "compared": 3,
                                         "left_tube": len(failed), "not_compared": 1}
    results["gate"]["trace_regressions"] = failed
    (run_dir / "results.json").write_text(json.dumps(results))
    return run_dir


def test_the_section_lists_the_signals_and_draws_the_moved_trace(tubed_run, monkeypatch):
    import hilqual.metrics.tube as tube

    def refuse(*args, **kwargs):
        raise AssertionError("the report draws the recorded comparison, it does not redo it")

    monkeypatch.setattr(tube, "tube_compare", refuse)
    content = build_content(tubed_run)
    part = content.tubes
    assert part["recorded"] and part["left"] == 1
    failed = [r for r in part["rows"] if r["status"] == "fail"]
    assert [r["signal"] for r in failed] == ["speed_meas_a_rad_s"]
    assert failed[0]["exit"].endswith(" s") and "leaves its tube" in failed[0]["reason"]
    (plot,) = part["plots"]
    assert plot.key == "tube-S1-speed-chirp" and "speed_meas_a_rad_s" in plot.caption
    figure = build_figure(plot)
    assert len(figure.axes) == 2                 # the signal and its close-up at the first exit
    labels = {t.get_text() for t in figure.axes[1].get_legend().get_texts()}
    assert {"tube", "approved", "this run"} <= labels
    assert any(text.startswith("first exit") for text in labels)
    assert plot in content.all_plots()


def test_the_page_says_it_and_escapes_the_text(tubed_run):
    (html,) = build_reports(tubed_run, pdf=False)
    page = html.read_text(encoding="utf-8")
    assert 'id="trace-baselines"' in page and "1 trace signal(s) out of their tubes" in page
    assert "pa&lt;script&gt;" in page and "<script>" not in page
    assert "no column &lt;b&gt;here&lt;/b&gt;" in page


def test_a_run_without_trace_baselines_says_so(tmp_path):
    content = build_content(write_demo_run(tmp_path / "run"))
    assert not content.tubes["recorded"] and content.tubes["plots"] == []
    assert "not recorded" in content.tubes["message"]
