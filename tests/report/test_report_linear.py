"""The report's linear-analysis section: drawn from what the run wrote, never computed."""

from __future__ import annotations

import json

from demo_run import write_demo_run

from hilqual.report.content import build_content
from hilqual.report.html import plot_svg, render_html

#: a document of the shape hilqual.analysis.summary.analysis_document writes
DOCUMENT = {
    "experiment": "P3-demo", "at_s": 1.98, "window_s": 0.1, "samples": 8, "period_s": 0.004,
    "operating_point": {"stuck": {"a": False, "b": True}, "states": {}},
    "modes": [
        {"frequency_hz": 3.95, "damping_ratio": 0.26, "z": [0.9, 0.09], "s_per_s": [-6.45, 24.8],
         "states": ["pressure_hose_a_pa", "speed_a_rad_s"], "participation": [0.5, 0.4], "motor_hose": "a"},
        {"frequency_hz": 0.0, "damping_ratio": 1.0, "z": [0.99, 0.0], "s_per_s": [-2.5, 0.0],
         "states": ["oil_temp_c"], "participation": [1.0]},
    ],
    "deadbeat_modes": 12,
    "motor_hose": {"a": {"median_frequency_hz": 3.95, "median_damping_ratio": 0.26,
                         "frequency_range_hz": [3.9, 4.0], "damping_range": [0.25, 0.27], "absent_share": 0.0},
                   "b": {"median_frequency_hz": None, "median_damping_ratio": None,
                         "frequency_range_hz": [None, None], "damping_range": [None, None], "absent_share": 1.0}},
    "margins": {"pressure_a": {"gain_margin_db": 9.5, "phase_crossover_hz": 12.0, "phase_margin_deg": 41.0,
                               "crossover_hz": 4.1, "delay_margin_s": 0.028, "stable_gain_db": [-30.0, 9.5],
                               "unstable_open_loop": []}},
}


def _with_linear(tmp_path, documents):
    run_dir = write_demo_run(tmp_path / "run")
    path = run_dir / "results.json"
    results = json.loads(path.read_text())
    for exp, document in zip(results["experiments"], documents):
        exp["linear_analysis"] = document
    path.write_text(json.dumps(results))
    return run_dir


def test_section_shows_modes_margins_and_pole_map(tmp_path):
    run_dir = _with_linear(tmp_path, [DOCUMENT])
    content = build_content(run_dir)
    first, rest = content.experiments[0], content.experiments[1:]
    linear = first["linear"]
    assert linear["at"] == "1.980 s" and not linear["error"]
    assert [(r["port"], r["frequency"], r["damping"]) for r in linear["motor_hose"]] == \
        [("a", "3.95", "0.260"), ("b", "—", "—")]
    assert linear["margins"][0]["phase"] == "41°" and linear["margins"][0]["delay"] == "28.0 ms"
    assert [p.title for p in linear["plots"]] == ["Pole map"]
    assert all(e["linear"] is None for e in rest)
    assert any(p.key.endswith("-poles") for p in content.all_plots())
    html = render_html(content, run_dir / "report.html").read_text()
    assert "Linear analysis at 1.980 s" in html
    svg = plot_svg(next(p for p in linear["plots"])).decode()
    assert "motor-hose a: 3.95 Hz" in svg


def test_error_and_malformed_documents_say_why(tmp_path):
    broken = {**DOCUMENT, "modes": [{"frequency_hz": 1.0}]}
    run_dir = _with_linear(tmp_path, [{"error": "the rig is an FMU: <nothing to differentiate>"}, broken])
    content = build_content(run_dir)
    errored, malformed = content.experiments[0]["linear"], content.experiments[1]["linear"]
    assert "FMU" in errored["error"] and errored["plots"][0].title == "Pole map"
    assert "s_per_s" in malformed["plots"][0].caption
    html = render_html(content, run_dir / "report.html").read_text()
    assert "&lt;nothing to differentiate&gt;" in html and "<nothing to" not in html
