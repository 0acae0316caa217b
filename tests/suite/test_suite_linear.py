"""``run-suite --linear`` / ``run --linear``: each experiment's linear analysis in its entry.

One short zero-flow experiment (Z2: 6 s, the loop linearised in ~5 s, a motor-hose mode on
port a) run once with ``--linear --jobs 2`` (the run and the analysis as two tasks of one
process pool) and once without; a failing analysis and a non-twin rig in-process.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from hilqual import adapters as adapters_module
from hilqual.analysis import summary as summary_module
from hilqual.analysis.summary import default_time
from hilqual.catalogue.loader import load_catalogue, load_experiment
from hilqual.cli import main
from hilqual.paths import DEFAULT_CATALOGUE
from hilqual.qualify.figures import load_figures
from hilqual.report import build_reports
from hilqual.suite.linear import NOT_TWIN_ERROR, LinearTask, plan_linear_tasks, run_linear_task
from hilqual.suite.runner import Task, plan_tasks
from suite_helpers import hilqual as hilqual_cli

EXPERIMENT = "Z2-pressure-steps-zero-flow"
#: the keys of hilqual.analysis.summary.analysis_document that every analysis has
DOCUMENT_KEYS = {"experiment", "at_s", "window_s", "samples", "period_s", "operating_point",
                 "modes", "deadbeat_modes", "motor_hose", "margins"}


def _entry(run_dir) -> dict:
    document = json.loads((run_dir / "results.json").read_text())
    (entry,) = document["experiments"]
    return entry


def _verdicts(entry: dict) -> tuple:
    """What the run measured and decided: metrics, criteria, health, status."""
    return entry["metrics"], entry["criteria"], entry["health"], entry["status"]


@pytest.fixture(scope="module")
def runs(built_once):
    """{"linear": (exit code, run folder), "plain": (...)}, each run in its own folder
    (shared, read only)."""
    out = {}
    for name, extra in (("linear", ["--linear", "--jobs", "2"]), ("plain", [])):
        def build(cwd, extra=extra):
            done = hilqual_cli("run-suite", "-k", "Z2", "--seeds", "1", "--out", "run",
                               "--no-report", "--history", "history.sqlite", *extra, cwd=cwd)
            assert done.returncode in (0, 1), done.stderr
            (cwd / "exit_code").write_text(str(done.returncode), encoding="utf-8")

        cwd = built_once(f"suite-linear-{name}", build)
        out[name] = (int((cwd / "exit_code").read_text(encoding="utf-8")), cwd / "run")
    return out


def test_linear_analysis_is_written_into_the_entry(runs):
    entry = _entry(runs["linear"][1])
    document = entry["linear_analysis"]
    assert DOCUMENT_KEYS <= set(document) and "error" not in document
    assert document["experiment"] == EXPERIMENT
    experiment = load_catalogue(DEFAULT_CATALOGUE).get(EXPERIMENT)
    # at = default_time: the window ends on the controller step nearest to it (1 ms)
    np.testing.assert_allclose(document["at_s"], default_time(experiment), atol=1e-3)
    assert document["modes"] and all({"frequency_hz", "damping_ratio", "states"} <= set(m)
                                      for m in document["modes"])
    assert {"pressure_a", "flow"} <= set(document["margins"])
    hose = document["motor_hose"]["a"]
    # a damped mode at all (0 < zeta < 1) and in the few-Hz band of the motor-hose mode
    # (~6 Hz by hand at zero flow); not a known answer, a plausibility band
    assert 0.0 < hose["median_damping_ratio"] < 1.0
    assert 1.0 < hose["median_frequency_hz"] < 30.0
    # a mode is marked only when the mode exists at the operating time itself (Z2's shaft a
    # is stuck there: the window's median comes from the instants before)
    marked = sum(m.get("motor_hose") == "a" for m in document["modes"])
    assert marked == (hose["at_operating_time"] is not None)
    assert "sweep_point" not in document  # Z2 is no sweep


def test_report_shows_the_section(runs, tmp_path):
    run_dir = Path(shutil.copytree(runs["linear"][1], tmp_path / "run"))
    build_reports(run_dir, pdf=False)
    html = (run_dir / "report.html").read_text(encoding="utf-8")
    assert "Linear analysis at " in html and "motor-hose mode" in html
    assert f'alt="Pole map of {EXPERIMENT}"' in html
    assert "No pole map" not in html and "No linear analysis" not in html


def test_without_linear_no_key_and_the_same_verdicts(runs):
    (code_linear, linear), (code_plain, plain) = runs["linear"], runs["plain"]
    assert _entry(plain)["linear_analysis"] is None  # schema 3: null when not asked for
    assert code_linear == code_plain
    # == on purpose: bit for bit (as test_suite_determinism); the analysis simulates on its
    # own, never on the run's seeds or records
    assert _verdicts(_entry(linear)) == _verdicts(_entry(plain))


def _run_in_process(tmp_path, name, *extra) -> tuple[int, dict]:
    code = main(["run", "S3-speed-step", "--seeds", "1", "--no-report", "--out",
                 str(tmp_path / name), *extra])
    return code, _entry(tmp_path / name)


def test_failing_analysis_is_the_entrys_error(tmp_path, monkeypatch, capsys):
    plain_code, plain = _run_in_process(tmp_path, "plain")

    def broken(*args, **kwargs):
        raise RuntimeError("no operating point here")

    monkeypatch.setattr(summary_module, "analysis_document", broken)
    code, entry = _run_in_process(tmp_path, "linear", "--linear")
    # the suite's task-error form (hilqual.errors.failure_text)
    assert entry["linear_analysis"] == {"error": "unexpected RuntimeError: no operating point here"}
    assert code == plain_code
    assert _verdicts(entry) == _verdicts(plain)
    assert ("linear analysis of S3-speed-step: error: unexpected RuntimeError"
            in capsys.readouterr().err)


def test_a_rig_that_is_not_the_twin_is_the_entrys_error(monkeypatch):
    monkeypatch.setattr(adapters_module, "make_adapter",
                        lambda *args, **kwargs: SimpleNamespace(kind="recorded",
                                                                linearizable=False))
    task = LinearTask(Task("S3-speed-step", str(DEFAULT_CATALOGUE / "S3-speed-step.toml"), 0, {},
                           {}, "traces:somewhere", {}, 0, None))
    result = run_linear_task(task)
    assert result.document == {"error": NOT_TWIN_ERROR.format(kind="recorded")}
    assert "rig kind recorded" in result.error


def test_one_linear_task_per_experiment_at_its_first_point_and_seed():
    figures = load_figures()
    experiments = [load_catalogue(DEFAULT_CATALOGUE).get(i)
                   for i in ("S3-speed-step", "B6-boom-stop-inertia")]
    tasks = plan_tasks(experiments, rig_path=None, rig_overrides={}, experiment_overrides={},
                       seeds=(4, 7), traces_dir=None, figures=figures)
    linear = plan_linear_tasks(tasks)
    assert [t.experiment_id for t in linear] == ["S3-speed-step", "B6-boom-stop-inertia"]
    for task in linear:
        spec = load_experiment(task.source, overrides=task.experiment_overrides)
        assert task.point == 0 and task.seed == int(spec.seed) + 4
    assert linear[1].point_values and linear[1].point_values == tasks[2].point_values
