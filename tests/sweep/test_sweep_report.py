"""sweep.html: the report of a sweep folder (written by hilqual sweep, re-rendered by
hilqual report)."""

from __future__ import annotations

import base64
import json
import re
import shutil

import pytest

from hilqual.cli import main
from hilqual.report.sweep import render_sweep_html


@pytest.fixture(scope="module")
def finished(finished_sweep):
    return finished_sweep


def test_sweep_writes_its_report_with_every_criterion_and_metric(finished):
    html = (finished / "sweep.html").read_text(encoding="utf-8")
    summary = json.loads((finished / "summary.json").read_text())
    for criterion in summary["criteria"]:
        assert criterion["name"] in html
        low, high = criterion["ci"]
        assert f"{criterion['probability']:.3f} [{low:.3f}, {high:.3f}]" in html
    for metric in summary["metrics"]:
        assert metric in html
    for parameter in summary["parameters"]:
        assert parameter in html
    assert "Content-Security-Policy" in html and "<script" not in html


def test_plots_are_inline_svg(finished):
    html = (finished / "sweep.html").read_text(encoding="utf-8")
    uris = re.findall(r'src="data:image/svg\+xml;base64,([^"]+)"', html)
    assert len(uris) == 3
    for uri in uris:
        assert b"<svg" in base64.b64decode(uri)[:2000]


def test_report_command_rerenders_a_sweep_folder(finished, tmp_path, capsys):
    copy = tmp_path / "copy"
    shutil.copytree(finished, copy)
    (copy / "sweep.html").unlink()
    assert main(["report", str(copy)]) == 0
    assert str(copy / "sweep.html") in capsys.readouterr().out
    assert (copy / "sweep.html").read_text() == (finished / "sweep.html").read_text()


def test_text_from_the_spec_is_escaped(finished, tmp_path):
    copy = tmp_path / "hostile"
    shutil.copytree(finished, copy)
    summary = json.loads((copy / "summary.json").read_text())
    summary["title"] = '<script>alert("x")</script>'
    summary["criteria"][0]["name"] = "<img src=x onerror=alert(1)>"
    (copy / "summary.json").write_text(json.dumps(summary))
    html = render_sweep_html(copy).read_text()
    assert "<script>" not in html and "<img src=x" not in html
    assert "&lt;script&gt;" in html and "&lt;img src=x onerror=alert(1)&gt;" in html


def test_missing_plots_are_named_not_fatal(finished, tmp_path):
    copy = tmp_path / "noplots"
    shutil.copytree(finished, copy)
    shutil.rmtree(copy / "plots")
    html = render_sweep_html(copy).read_text()
    assert "Not drawn: metrics, pass_probability, sensitivity" in html


@pytest.mark.parametrize("content, message", [
    (None, "no summary.json"), ("{not json", "not valid JSON"), ('{"schema": 2}', "schema must be 1"),
    ('{"schema": 1, "metrics": {}}', "has no 'criteria'")])
def test_bad_sweep_folder_exits_2_naming_the_file(tmp_path, capsys, content, message):
    folder = tmp_path / "bad"
    folder.mkdir()
    if content is not None:
        (folder / "summary.json").write_text(content)
        # a summary.json alone marks a sweep folder for hilqual report
    assert main(["report", str(folder)]) == 2
    err = capsys.readouterr().err
    assert message in err or (content is None and "results.json" in err)
    assert not (folder / "sweep.html").exists()
