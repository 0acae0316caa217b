"""A lab's own experiment: no thesis figure, criteria written in the experiment (kind ``user``,
provenance ``user``), required by the gate and shown in the report."""

import json
import xml.etree.ElementTree as ET

import pytest

from suite_helpers import DATA

from hilqual.results import load_results

S3 = (DATA / "ok" / "S3-speed-step-short.toml").read_text()
OWN = (S3.replace('id = "S3-speed-step-short"', 'id = "U1-lab-speed-step"')
         .replace('figures = ["S3", "S4"]\n', "")
         .split("[[criteria]]")[0] + '''
[[criteria]]
name = "settles-within-60-ms"
metric = "settling_time_s"
band = { at_most = 0.06 }
reason = "our servo spec, section 4.2"

[[criteria]]
name = "delay-under-1-ms"
metric = "delay_s"
band = { at_most = 0.001 }
''')


@pytest.fixture
def own_run(run_cli, tmp_path):
    folder = tmp_path / "catalogue"
    folder.mkdir()
    (folder / "U1-lab-speed-step.toml").write_text(OWN)
    result = run_cli("run-suite", "--catalogue", folder, "--seeds", "1", "--no-report",
                     "--out", tmp_path / "run")
    return result, tmp_path / "run"


def test_user_criteria_are_the_users_and_the_gate_requires_them(own_run):
    result, run = own_run
    assert result.returncode == 1, result.stdout + result.stderr  # the 1 ms delay fails
    document = json.loads((run / "results.json").read_text())
    (entry,) = document["experiments"]
    assert entry["figures"] == []
    criteria = {c["figure"]: c for c in entry["criteria"]}
    assert set(criteria) == {"settles-within-60-ms", "delay-under-1-ms"}
    for c in criteria.values():
        assert (c["kind"], c["provenance"], c["required"]) == ("user", "user", True)
    assert criteria["settles-within-60-ms"]["verdict"] == "pass"
    assert criteria["delay-under-1-ms"]["verdict"] == "fail"
    results = load_results(run)
    assert next(c for c in results.experiments[0].criteria
                if c.figure == "delay-under-1-ms").counted is True
    assert results.fidelity["user"].model_dump(by_alias=True) == {"pass": 1, "fail": 1,
                                                                  "error": 0}
    counted = [(r.figure, r.metric) for r in results.counted]
    assert counted == [("delay-under-1-ms", "delay_s")]
    junit = ET.parse(run / "junit.xml").getroot()
    failed = [c.get("name") for c in junit.iter("testcase") if c.find("failure") is not None]
    assert failed == ["delay-under-1-ms:delay_s [user]"]
    assert "REQUIRED FAIL U1-lab-speed-step delay-under-1-ms:delay_s" in result.stdout


def test_the_report_shows_the_users_criteria(own_run):
    from hilqual.report import build_reports

    _, run = own_run
    (html,) = build_reports(run, pdf=False, parallel=False)
    page = html.read_text(encoding="utf-8")
    assert "settles-within-60-ms" in page and "delay-under-1-ms" in page
    assert "user" in page


@pytest.mark.parametrize("criterion, key, problem", [
    ('name = "x"\nmetric = "delay_s"', "criteria[0]", "band"),
    ('figure = "S3"\nname = "x"\nmetric = "delay_s"\nband = { at_most = 1.0 }', "criteria[0]",
     "not both"),
    ('name = "has space"\nmetric = "delay_s"\nband = { at_most = 1.0 }', "criteria[0].name",
     "letters, digits"),
    ('name = "x"\nmetric = "delay_s"\nband = { at_most = nan }', "criteria[0].band", "finite"),
])
def test_a_malformed_user_criterion_is_an_input_error(criterion, key, problem, run_cli,
                                                     tmp_path):
    folder = tmp_path / "catalogue"
    folder.mkdir()
    text = OWN.split("[[criteria]]")[0] + "[[criteria]]\n" + criterion + "\n"
    (folder / "U1-lab-speed-step.toml").write_text(text)
    result = run_cli("run-suite", "--catalogue", folder, "--out", tmp_path / "run")
    assert result.returncode == 2, result.stdout + result.stderr
    assert key in result.stderr and problem in result.stderr
    assert not (tmp_path / "run").exists() and not (tmp_path / "reports").exists()
