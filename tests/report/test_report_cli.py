"""``hilqual report RUN_DIR`` re-renders from results.json without simulating."""

import importlib
import os
import subprocess
import sys

import pytest
from demo_run import write_demo_run

from hilqual import cli


def test_rerender_without_simulating(tmp_path, monkeypatch, capsys):
    run_dir = write_demo_run(tmp_path / "run")
    import hilqual.rig

    def refuse(*args, **kwargs):
        raise AssertionError("hilqual report must not simulate")

    # the package's simulate(), the twin module's and the engine run under both
    monkeypatch.setattr(importlib.import_module("hilqual.rig.scenario"), "run_scenario", refuse)
    monkeypatch.setattr(importlib.import_module("hilqual.rig.twin"), "simulate", refuse)
    monkeypatch.setattr(hilqual.rig, "simulate", refuse)
    assert cli.main(["report", str(run_dir)]) == 0
    printed = capsys.readouterr()
    assert "report.html" in printed.out and "report.pdf" in printed.out
    for step in (f"report: reading {run_dir}", "plots: ", f"report: laying out {run_dir}",
                 f"report: writing {run_dir / 'report.pdf'}",
                 f"report: writing {run_dir / 'report.html'}"):   # the steps, on stderr
        assert step in printed.err, step
    first = (run_dir / "report.html").stat().st_mtime_ns
    assert cli.main(["report", str(run_dir), "--no-pdf"]) == 0
    assert "0 to draw" in capsys.readouterr().err   # every plot read back from the cache
    assert (run_dir / "report.html").stat().st_mtime_ns >= first
    assert cli.main(["report", str(run_dir), "--no-pdf", "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    assert (run_dir / "report.pdf").stat().st_size > 10_000
    assert not [p for p in run_dir.iterdir() if p.name.endswith(".tmp")]


def test_subprocess_end_to_end(tmp_path):
    run_dir = write_demo_run(tmp_path / "run")
    done = subprocess.run([sys.executable, "-m", "hilqual.cli", "report", str(run_dir)],
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert done.returncode == 0, done.stderr
    assert (run_dir / "report.html").is_file() and (run_dir / "report.pdf").is_file()


@pytest.mark.parametrize("make, message", [
    (lambda d: None, "no such run folder"),
    (lambda d: d.mkdir(), "no results.json"),
    (lambda d: (d.mkdir(), (d / "results.json").write_text("{not json")), "not valid JSON"),
    (lambda d: (d.mkdir(), (d / "results.json").write_text('{"schema": 4}')),
     "schema must be 1 or 2 or 3"),
    (lambda d: (d.mkdir(), (d / "results.json").write_text('{"schema": 2, "experiments": {}}')),
     "'experiments' must be a list"),
])
def test_bad_run_folder_exits_2(tmp_path, capsys, make, message):
    run_dir = tmp_path / "run"
    make(run_dir)
    assert cli.main(["report", str(run_dir)]) == 2
    err = capsys.readouterr().err
    assert message in err and str(run_dir) in err
    assert not run_dir.is_dir() or not (run_dir / "report.html").exists()


def test_missing_trace_shown_rest_renders(tmp_path):
    run_dir = write_demo_run(tmp_path / "run")
    (run_dir / "traces" / "S1-speed-chirp.csv").unlink()
    from hilqual.report import build_reports

    build_reports(run_dir, pdf=False)
    html = (run_dir / "report.html").read_text(encoding="utf-8")
    assert "trace file missing" in html and "S1-speed-chirp.csv" in html
    assert "B6-boom-stop-inertia" in html


def test_pdf_unavailable_exits_1_with_the_html_written(tmp_path, monkeypatch, capsys):
    from hilqual.report import pdf

    def unavailable():
        raise pdf.PdfUnavailable("report.pdf needs WeasyPrint and Pango (no pango); install "
                                 "the system packages with .ci/install-system-deps")

    monkeypatch.setattr(pdf, "_weasyprint", unavailable)
    run_dir = write_demo_run(tmp_path / "run")
    assert cli.main(["report", str(run_dir)]) == 1
    captured = capsys.readouterr()
    assert "install-system-deps" in captured.err and "report.html" in captured.out
    assert (run_dir / "report.html").is_file() and not (run_dir / "report.pdf").exists()


def test_the_next_run_of_the_same_experiment_reads_its_plots_back(tmp_path, capsys):
    """Two runs of one experiment write the same data with another run id in each trace
    file: the second run's report draws no plot (the plot cache knows a trace by its data)."""
    for name in ("first", "second"):
        out = tmp_path / name
        assert cli.main(["run", "S3-speed-step", "--seed", "0", "--out", str(out),
                         "--no-report", "-q"]) == 0
        assert cli.main(["report", str(out), "--no-pdf"]) == 0
    assert "0 to draw" in capsys.readouterr().err.split("report: reading")[-1]
