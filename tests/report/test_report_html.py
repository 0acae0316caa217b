"""report.html: the gate on the first screen, self-contained, escaped, tolerant of missing keys,
and rendering in headless Chromium."""

import json
import re
from html.parser import HTMLParser

import pytest
from demo_run import HOSTILE
from report_helpers import need

from chromium_cdp import chromium_binary, render_report


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags, self.srcs, self.hrefs, self.text = [], [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        attrs = dict(attrs)
        if "src" in attrs:
            self.srcs.append(attrs["src"])
        if "href" in attrs:
            self.hrefs.append(attrs["href"])

    def handle_data(self, data):
        self.text.append(data)


def _parse(path):
    parser = _Collect()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser


def _text(path) -> str:
    """The page's text, whitespace collapsed (a name split at <wbr> joined again)."""
    parser = _Collect()
    parser.feed(path.read_text(encoding="utf-8").replace("<wbr>", ""))
    return re.sub(r"\s+", " ", " ".join(parser.text))


@pytest.fixture(scope="module")
def first_screen(rendered_run, tmp_path_factory):
    need("chromium")
    shot = tmp_path_factory.mktemp("shot") / "first_screen.png"
    result = render_report(rendered_run / "report.html", shot, chromium_binary())
    return result, shot


def test_first_screen_states_the_gate(first_screen, rendered_run):
    """PASS/FAIL in large type, the exit code, every required verdict (H1 per experiment,
    xfail marked), the regression with baseline -> current, and the baseline."""
    result, shot = first_screen
    text = re.sub(r"([_.])\s+", r"\1", result["first_screen_text"])  # names split at <wbr>
    results = json.loads((rendered_run / "results.json").read_text())
    gate = results["gate"]
    assert "GATE FAIL" in text
    assert result["gate_font_px"] >= 32
    assert re.search(r"exit code\s+1\b", text)
    for row in gate["required"]:
        assert row["experiment"] in text, row
    for figure in ("K3", "Q1", "Q2"):
        assert figure in text
    assert re.search(r"C1-flow-to-pressure\s+xfail", text)     # expected unfit, marked
    assert re.search(r"B3-backhoe-raise-lower\s+fail", text)
    assert "12.4 → 11.6" in text and "bandwidth_90deg_hz" in text
    assert "synthetic-baseline-0001" in text and "2026-12-13" in text
    assert "predicted" in text and "configuration" in text   # the fidelity score follows
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_baseline_said_so(minimal_run):
    html = _text(minimal_run / "report.html")
    assert "baseline no baseline" in html
    assert "No regression against no baseline" in html


def test_missing_optional_keys_read_dash(minimal_run):
    """A schema 2 document without its optional keys still renders, saying what is missing."""
    html = _text(minimal_run / "report.html")
    assert "started / finished 2026-12-14T05:00:00+00:00 / —" in html
    assert "catalogue —" in html
    assert "Fidelity score not recorded" in html
    assert "Citations not recorded by this run" in html
    assert "Real-backhoe features not recorded by this run" in html
    assert "Comparisons with reference traces not recorded by this run" in html
    assert "Rig parameters not recorded by this run" in html
    assert "health not recorded by this run" in html       # the first experiment's


def test_schema_1_folder_renders(rendered_run, tmp_path):
    """An older run folder (schema 1: no gate record) renders with its summary's gate."""
    from hilqual.report import build_reports

    doc = json.loads((rendered_run / "results.json").read_text())
    old = {k: doc[k] for k in ("hilqual_version", "run_id", "started_at", "seed")}
    old.update(schema=1, rig={"name": "gatech-2005", "sha256": "x"},
               summary={"pass": 1, "fail": 0, "error": 0, "gate": "pass", "baseline": None},
               experiments=[{k: e[k] for k in ("id", "title", "figures", "status", "error",
                                              "wall_s", "metrics", "trace")}
                            | {"criteria": [{k: c[k] for k in ("figure", "metric", "kind",
                                                               "expected", "measured",
                                                               "verdict", "reason", "margin")}
                                            for c in e["criteria"]]}
                            for e in doc["experiments"][:2]])
    (tmp_path / "traces").mkdir()
    for e in old["experiments"]:
        (tmp_path / e["trace"]).write_bytes((rendered_run / e["trace"]).read_bytes())
    (tmp_path / "results.json").write_text(json.dumps(old))
    build_reports(tmp_path, pdf=False)
    html = _text(tmp_path / "report.html")
    assert "GATE PASS" in html and "Required verdicts not recorded" in html
    assert "No frequency response recorded by this run" in html
    assert "3/3 seeds" not in html and "—" in html


def test_self_contained(rendered_run):
    page = _parse(rendered_run / "report.html")
    assert page.srcs, "plots are inline images"
    assert all(src.startswith("data:image/svg+xml;base64,") for src in page.srcs)
    assert all(href.startswith("#") for href in page.hrefs)   # nothing fetched from outside
    assert "script" not in page.tags and "link" not in page.tags


def test_content(rendered_run):
    html = _text(rendered_run / "report.html")
    for text in ("S1-speed-chirp", "B6-boom-stop-inertia", "Verdicts", "Rig parameters",
                 "Citations", "Driscoll", "synthetic_fig57_raise_lower", "SYNTHETIC",
                 "4.7 Hz", "speed_controller.kp", "Frequency response", "fitted to",
                 "The step responses show", "Configuration read back",
                 "fitted (speed_controller.kp, speed_controller.ki)", "Health (H1): fail",
                 "limit cycle after the last command change", "12 s … 16 s",
                 "Expected unfit", "xfail: expected failure, not counted", "1/3 seeds",
                 "Lawrence Berkeley National Laboratory"):
        assert text in html, text
    results = json.loads((rendered_run / "results.json").read_text())
    n_criteria = sum(len(e["criteria"]) for e in results["experiments"])
    # every criterion: a row of the verdict tables and one in its experiment
    assert html.count("seeds") >= 2 * n_criteria


def test_configuration_rows_apart(rendered_run):
    """The read-back criterion is in its own table, not among the fidelity verdicts."""
    html = (rendered_run / "report.html").read_text(encoding="utf-8").replace("<wbr>", "")
    verdicts = html.split('id="verdicts"')[1].split('id="configuration"')[0]
    configuration = html.split('id="configuration"')[1].split('id="experiments"')[0]
    assert "motor_nominal_torque_nm" not in verdicts
    assert "motor_nominal_torque_nm" in configuration


def test_margins_read_as_words(rendered_run):
    html = _text(rendered_run / "report.html")
    assert "inside, 80 % of the half-band from the edge" in html      # P3 0.29 in 0.25..0.35
    assert "outside by 0.3 band widths" in html                        # P3 0.21 vs 0.08..0.18
    assert "outside by 22 % of the threshold" in html                  # B4 610 vs <= 500
    assert not re.search(r"[+-]\d{3,} %", html)                        # no "+14464 %"


def test_hostile_text_is_escaped(hostile_run):
    """Titles, notes, reasons and metadata with markup show as text (jinja2 autoescape)."""
    html = (hostile_run / "report.html").read_text(encoding="utf-8")
    assert "<script>" not in html
    assert "<img src=x" not in html
    assert "&lt;script&gt;alert(&#34;x&#34;)&lt;/script&gt;" in html
    assert "&lt;img src=x onerror=alert(2)&gt;" in html
    assert "{{ 7*7 }}" in html          # template syntax in data is not evaluated
    page = _parse(hostile_run / "report.html")
    assert "script" not in page.tags
    assert page.tags.count("img") == len(page.srcs)   # the only images are the plots
    assert all(src.startswith("data:image/svg+xml;base64,") for src in page.srcs)


def test_hostile_text_does_not_run_in_chromium(hostile_run, tmp_path):
    need("chromium")
    result = render_report(hostile_run / "report.html", tmp_path / "hostile.png",
                           chromium_binary())
    assert result["script_elements"] == 0
    assert not result["errors"], result["errors"]
    assert HOSTILE in result["title"]  # the run id, shown as text in the page title


def test_chromium_render(first_screen):
    """No console errors; every plot has a non-zero rendered size."""
    result, _ = first_screen
    assert not result["errors"], result["errors"]
    images = result["images"]
    assert len(images) >= 8
    for image in images:
        assert image["complete"] and image["natural"] > 0, image
        assert image["width"] > 100 and image["height"] > 50, image


def test_narrow_window(rendered_run, tmp_path):
    need("chromium")
    result = render_report(rendered_run / "report.html", tmp_path / "narrow.png",
                           chromium_binary(), width=800)
    assert all(0 < image["width"] <= 800 for image in result["images"])
    assert "GATE FAIL" in result["first_screen_text"]
