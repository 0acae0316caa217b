"""``pytest --hilqual`` in a fresh process against the known-answer FMU, compared with
``hilqual run-suite`` on the same catalogue, rig and seeds."""

import json
import xml.etree.ElementTree as ET

from cli_runs import hilqual_cli, pytest_cli
from hilqual.catalogue.loader import load_catalogue, resolve_criteria
from hilqual.pytest_plugin import item_names, item_outcome
from hilqual.qualify.figures import load_figures
from hilqual.results import results_from_document

COUNTED_H1 = ("fail", "error", "xpass")


def _plugin(catalogue, fmu, folder, *args):
    # OPTION=PATH: pytest would take a bare PATH after an option it does not know yet for a
    # test path, and set its rootdir above both
    return pytest_cli("--hilqual", f"--hilqual-rig={fmu}", f"--hilqual-catalogue={catalogue}",
                      "--hilqual-seeds=1", f"--junitxml={folder / 'junit.xml'}", "-rA", *args,
                      cwd=folder)


def _suite(catalogue, fmu, folder, *args):
    done = hilqual_cli("run-suite", "--rig", fmu, "--catalogue", catalogue, "--seeds", "1",
                       "--no-report", "--baseline", "none", "--out", folder / "run", *args,
                       cwd=folder)
    assert done.returncode in (0, 1), done.stderr[-3000:]
    return done.returncode, json.loads((folder / "run" / "results.json").read_text(encoding="utf-8"))


def _junit(path) -> dict[tuple[str, str], tuple[str, dict]]:
    """(experiment, item) -> (passed | failed | xfailed, the item's properties)."""
    cases = {}
    for case in ET.parse(path).getroot().iter("testcase"):
        properties = {p.get("name"): p.get("value") for p in case.iter("property")}
        if case.find("failure") is not None:
            state = "failed"
        elif (skipped := case.find("skipped")) is not None:
            state = "xfailed" if skipped.get("type") == "pytest.xfail" else "skipped"
        else:
            state = "passed"
        cases[(case.get("classname"), case.get("name"))] = (state, properties)
    return cases


def _expected_items(catalogue, document) -> dict[tuple[str, str], tuple[str, str]]:
    """(experiment, item) -> (pytest state, hilqual outcome) from run-suite's results.json."""
    figures = load_figures()
    specs = load_catalogue(catalogue, figures=figures)
    out = {}
    for entry in document["experiments"]:
        names = item_names(resolve_criteria(specs.get(entry["id"]), figures))
        assert len(names) == len(entry["criteria"])
        for name, c in zip(names, entry["criteria"]):
            counted = c["required"] and c["outcome"] in COUNTED_H1
            out[(entry["id"], name)] = (item_outcome(c["outcome"], counted), c["outcome"])
        health = entry["health"]["outcome"]
        out[(entry["id"], "whole_record_health[H1]")] = (item_outcome(health, health in COUNTED_H1),
                                                         health)
    return out


def _agree(cases, expected) -> None:
    assert set(cases) == set(expected)
    for key, (state, outcome) in expected.items():
        assert cases[key][0] == state, key
        assert cases[key][1]["outcome"] == outcome, key


def test_k_s1_runs_only_s1_and_agrees_with_run_suite(plugin_catalogue, plugin_fmu, tmp_path):
    done = _plugin(plugin_catalogue, plugin_fmu, tmp_path, "-k", "S1")
    code, document = _suite(plugin_catalogue, plugin_fmu, tmp_path, "-k", "S1")
    assert document["catalogue"]["experiments"] == ["S1-speed-chirp"]
    cases = _junit(tmp_path / "junit.xml")
    assert {experiment for experiment, _ in cases} == {"S1-speed-chirp"}
    assert sorted(name for _, name in cases) == sorted([
        "bandwidth_90deg_hz[S1]", "bandwidth_90deg_hz[K3]", "torque_share_at_bandwidth_pct",
        "whole_record_health[H1]"])
    _agree(cases, _expected_items(plugin_catalogue, document))
    # S2's 40 % against ~60 %: a fidelity miss, xfail with its reason; the gate passes
    assert cases[("S1-speed-chirp", "torque_share_at_bandwidth_pct")][0] == "xfailed"
    assert done.returncode == code == 0, done.stdout[-3000:]
    assert "XFAIL S1-speed-chirp::torque_share_at_bandwidth_pct - S2 fidelity [fail" in done.stdout
    assert "1 of 5 experiments run" in done.stdout  # the deselected ones never ran


def test_every_outcome_agrees_with_run_suite(plugin_catalogue, plugin_fmu, tmp_path):
    done = _plugin(plugin_catalogue, plugin_fmu, tmp_path)
    code, document = _suite(plugin_catalogue, plugin_fmu, tmp_path)
    cases = _junit(tmp_path / "junit.xml")
    _agree(cases, _expected_items(plugin_catalogue, document))
    failed = sorted(key for key, (state, _) in cases.items() if state == "failed")
    # a requirement that fails, and a pass where an expected failure was declared
    assert failed == [("K3-narrow-speed-chirp", "bandwidth_90deg_hz"),
                      ("S3-unfit-speed-step", "whole_record_health[H1]")]
    assert cases[failed[1]][1]["outcome"] == "xpass"
    assert len(failed) == len(results_from_document(document).counted)
    assert {state for state, _ in cases.values()} == {"passed", "failed", "xfailed"}
    assert done.returncode == code == 1
    junit = ET.parse(tmp_path / "junit.xml").getroot()
    assert int(junit.find("testsuite").get("failures")) == len(results_from_document(document).counted)
    assert "5 of 5 experiments run" in done.stdout


def test_x_stops_before_the_next_experiment_runs(plugin_catalogue, plugin_fmu, tmp_path):
    done = _plugin(plugin_catalogue, plugin_fmu, tmp_path, "-x")
    assert done.returncode == 1
    assert "1 failed" in done.stdout and "K3-narrow-speed-chirp::bandwidth_90deg_hz" in done.stdout
    assert f"1 of {len(list(plugin_catalogue.glob('*.toml')))} experiments run" in done.stdout


def test_k_by_figure_and_kind(plugin_catalogue, plugin_fmu, tmp_path):
    done = _plugin(plugin_catalogue, plugin_fmu, tmp_path, "-k", "K3 and requirement and not H1",
                   "--collect-only", "-q")
    assert done.returncode == 0
    items = [line for line in done.stdout.splitlines() if "::" in line]
    assert items == ["K3-narrow-speed-chirp::bandwidth_90deg_hz",
                     "S1-speed-chirp::bandwidth_90deg_hz[K3]"]


def test_without_hilqual_nothing_is_collected(tmp_path, plugin_catalogue):
    (tmp_path / "test_one.py").write_text("def test_one():\n    pass\n")
    done = pytest_cli("--collect-only", "-q", f"--hilqual-catalogue={plugin_catalogue}",
                      cwd=tmp_path)
    assert done.returncode == 0, done.stdout
    assert [line for line in done.stdout.splitlines() if "::" in line] == ["test_one.py::test_one"]


def test_bad_input_is_a_usage_error(tmp_path, plugin_catalogue):
    """(the options' other errors: test_plugin_items.py::test_bad_options)"""
    done = pytest_cli("--hilqual", f"--hilqual-catalogue={plugin_catalogue}",
                      "--hilqual-rig=absent.fmu", cwd=tmp_path)
    assert done.returncode == 4  # pytest's usage error; nothing ran
    assert f"ERROR: hilqual: {tmp_path / 'absent.fmu'}: no such FMU file" in done.stderr
    assert list(tmp_path.iterdir()) == []
