"""``hilqual compare``: the motor rig against the servo-valve rig, figure by figure, metric by
metric, verdicts, plots overlaid; HTML and PDF in the report's style; input errors exit 2."""

import json
import re
import shutil

import pytest

from hilqual.cli import main
from hilqual.compare import build_comparison
from hilqual.compare.content import NOT_IN_RUN, compare_runs
from hilqual.errors import InputError

EXPERIMENTS = ("P4-pressure-chirp-flow", "Z2-pressure-steps-zero-flow", "C4-pressure-to-flow-1000lb")


@pytest.fixture(scope="module")
def runs(built_once):
    """Two small runs of the same experiments: the motor rig and the servo-valve rig (shared,
    read only)."""
    def build(root):
        for name, rig in (("motor", "gatech-2005"), ("servo", "servo-valve-ramden")):
            code = main(["run", *EXPERIMENTS, "--rig", rig, "--seed", "0", "--out",
                         str(root / name), "--no-report"])
            assert code in (0, 1)

    root = built_once("compare-runs", build)
    return root / "motor", root / "servo"


def test_every_figure_is_present_for_both(runs):
    comparison = compare_runs(runs)
    assert [r.meta["adapter"] for r in comparison.runs] == ["twin", "servo_valve"]
    figures_in_runs = set()
    for run_dir in runs:
        document = json.loads((run_dir / "results.json").read_text())
        figures_in_runs |= {c["figure"] for e in document["experiments"] for c in e["criteria"]}
    shown = {f["id"] for f in comparison.figures}
    assert figures_in_runs | {"H1"} <= shown
    for figure in comparison.figures:
        assert figure["rows"], figure["id"]
        for row in figure["rows"]:
            assert len(row["cells"]) == 2
            assert all(cell["present"] for cell in row["cells"]), (figure["id"], row)
    for exp in comparison.experiments:
        assert all(len(m["cells"]) == 2 for m in exp["metrics"])
    p4 = next(e for e in comparison.experiments if e["id"].startswith("P4"))
    bandwidth = next(m for m in p4["metrics"] if m["name"] == "bandwidth_90deg_hz")
    motor, servo = (float(c["value"].split()[0]) for c in bandwidth["cells"])
    assert servo > 3 * motor


def test_html_and_pdf_with_every_figure_and_the_overlays(runs, tmp_path):
    written = build_comparison(runs, tmp_path / "cmp", parallel=False)
    html, pdf = tmp_path / "cmp" / "compare.html", tmp_path / "cmp" / "compare.pdf"
    assert written == [html, pdf]
    assert pdf.read_bytes().startswith(b"%PDF") and pdf.stat().st_size > 10_000
    page = html.read_text()
    for figure in compare_runs(runs).figures:
        assert f'id="fig-{figure["id"]}"' in page
    for exp in EXPERIMENTS:
        assert f"{exp}: every run" in page or f"alt=\"Time traces of {exp}\"" in page
    assert page.count('alt="Frequency responses of P4-pressure-chirp-flow"') == 1  # one pair
    assert "gatech-2005 (twin)" in page and "servo-valve-ramden (servo_valve)" in page
    assert "<script" not in page


def test_a_run_without_an_experiment_reads_not_in_this_run(runs, tmp_path):
    partial = tmp_path / "partial"
    assert main(["run", "P4-pressure-chirp-flow", "--rig", "servo-valve-ramden", "--seed", "0",
                 "--out", str(partial), "--no-report"]) in (0, 1)
    comparison = compare_runs([*runs, partial])
    z2 = next(e for e in comparison.experiments if e["id"].startswith("Z2"))
    assert z2["health"][2]["measured"] == NOT_IN_RUN and z2["health"][0]["present"]
    labels = [r.label for r in comparison.runs]
    assert len(set(labels)) == 3 and labels[2].startswith("servo-valve-ramden (servo_valve) ")


def test_text_from_results_is_escaped(runs, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(runs[1], copy)
    path = copy / "results.json"
    document = json.loads(path.read_text())
    document["experiments"][0]["title"] = "<script>alert(1)</script>"
    document["experiments"][0]["metrics"]["bandwidth_90deg_hz"]["reason"] = "<b>bold</b>"
    path.write_text(json.dumps(document))
    build_comparison([copy, runs[0]], tmp_path / "esc", pdf=False, parallel=False)
    page = (tmp_path / "esc" / "compare.html").read_text()
    assert "<b>bold" not in page and "&lt;b&gt;bold&lt;/b&gt;" in page
    assert "<script>alert" not in page and "&lt;script&gt;alert(1)&lt;/script&gt;" in page


def test_input_errors(runs, tmp_path, capsys):
    with pytest.raises(InputError, match="at least two"):
        compare_runs(runs[:1])
    with pytest.raises(InputError, match="given twice"):
        compare_runs([runs[0], runs[0]])
    assert main(["compare", str(runs[0]), str(tmp_path / "absent")]) == 2
    assert "no such run folder" in capsys.readouterr().err
    out = tmp_path / "cli"
    assert main(["compare", *map(str, runs), "--out", str(out), "--no-pdf"]) == 0
    assert (out / "compare.html").is_file() and not (out / "compare.pdf").exists()
    assert re.search(r"compare\.html", capsys.readouterr().out)


def test_a_what_if_run_is_labelled_with_its_set_values(tmp_path):
    from hilqual.compare.content import run_label
    from hilqual.report.run import RunData
    from hilqual.results import results_from_document

    def run(rig_overrides, experiment_overrides, run_id):
        results = {"schema": 3, "hilqual_version": "0", "started_at": "t", "seeds": [0],
                   "gate": {"verdict": "pass"}, "experiments": [],
                   "run_id": run_id, "rig": {"name": "gatech-2005", "adapter": "twin",
                                            "overrides": rig_overrides},
                   "catalogue": {"overrides": experiment_overrides}}
        return RunData(tmp_path / run_id, results, [], typed=results_from_document(results))

    taken: set[str] = set()
    plain = run_label(run({}, {}, "a"), taken)
    what_if = run_label(run({"amplifier.torque_limit": "9.75 N*m"},
                            {"environment.mass": "1000 lb"}, "b"), taken)
    assert plain == "gatech-2005 (twin)"
    assert what_if == ("gatech-2005 (twin) with amplifier.torque_limit=9.75 N*m, "
                       "environment.mass=1000 lb")
    assert run_label(run({}, {}, "c"), taken) == "gatech-2005 (twin) c"  # the same: its run id


def test_a_run_the_results_model_does_not_read_is_refused_naming_it(tmp_path):
    """compare reads the typed results: a partial schema-2 document (one the report still
    renders) is refused, naming its file."""
    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.json").write_text(
            json.dumps({"schema": 2, "experiments": [{"id": "X"}]}))
    with pytest.raises(InputError, match="compare reads") as raised:
        compare_runs([tmp_path / "a", tmp_path / "b"])
    assert raised.value.file == str(tmp_path / "a" / "results.json")
