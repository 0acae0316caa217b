"""The plugin's pieces in this process: item names, the outcome map, the experiments a
reference check reads, and that each experiment runs once however many items ask."""

from collections import Counter
from types import SimpleNamespace

import pytest

import hilqual.suite.runner as runner
from hilqual.catalogue.loader import load_catalogue, resolve_criteria
from hilqual.errors import InputError
from hilqual.metrics.health import HealthMetrics
from hilqual.pytest_plugin import CatalogueRun, item_names, item_outcome, referenced
from hilqual.qualify.figures import load_figures
from hilqual.qualify.measure import Measurement
from hilqual.suite.runner import TaskResult
from hilqual.suite.session import DEFAULT_CATALOGUE
from hilqual.suite.verdicts import evaluate_experiments


@pytest.fixture(scope="module")
def figures():
    return load_figures()


@pytest.fixture(scope="module")
def bundled(figures):
    return load_catalogue(DEFAULT_CATALOGUE, figures=figures)


def _names(bundled, figures, experiment_id):
    return item_names(resolve_criteria(bundled.get(experiment_id), figures))


def test_names_known_answers(bundled, figures):
    assert _names(bundled, figures, "S1-speed-chirp") == [
        "bandwidth_90deg_hz[S1]", "torque_share_at_bandwidth_pct", "bandwidth_90deg_hz[K3]"]
    assert _names(bundled, figures, "B6-boom-stop-inertia") == [
        "frequency_hz[B6-trend]", "frequency_hz[B6-approx-inertia-250]",
        "frequency_hz[B6-approx-inertia-100]", "speed_tracking_nrmse_b_pct"]
    assert _names(bundled, figures, "C2-flow-to-pressure-70000lb") == [
        "torque_noise_share_pct[C2-at_least]", "torque_noise_share_pct[C2-greater_than_reference]"]


def test_names_are_unique_in_every_experiment(bundled, figures):
    for experiment in bundled.experiments:
        resolved = resolve_criteria(experiment, figures)
        names = item_names(resolved)
        assert len(names) == len(resolved) and len(set(names)) == len(names), experiment.id
        assert "whole_record_health[H1]" not in names


def _criterion(figure, metric, band="approx"):
    return SimpleNamespace(figure=figure, metric=metric, check=SimpleNamespace(at=None),
                           band=SimpleNamespace(expected=lambda: {band: 1.0}))


def test_names_count_what_is_still_alike():
    resolved = [_criterion("X1", "m"), _criterion("X1", "m"), _criterion("X1", "m"),
                _criterion("X2", "m", "at_most"), _criterion("X1", "n")]
    assert item_names(resolved) == ["m[X1-approx]", "m[X1-approx-2]", "m[X1-approx-3]", "m[X2]", "n"]


@pytest.mark.parametrize("outcome, counted, state", [
    ("pass", False, "passed"),
    ("fail", True, "failed"),      # a required verdict that fails
    ("error", True, "failed"),     # ... or errs
    ("xpass", True, "failed"),     # a pass where the thesis's rig failed (expected_unfit)
    ("fail", False, "xfailed"),    # a fidelity miss
    ("error", False, "xfailed"),   # a fidelity error
    ("xfail", False, "xfailed"),   # an expected failure
])
def test_outcomes_follow_the_gate(outcome, counted, state):
    assert item_outcome(outcome, counted) == state


def test_referenced_experiments(bundled, figures):
    pool = bundled.experiments
    ids = lambda experiments: [e.id for e in experiments]  # noqa: E731
    assert ids(referenced(bundled.get("C2-flow-to-pressure-70000lb"), pool, figures)) == [
        "C1-flow-to-pressure-30000lb"]
    assert ids(referenced(bundled.get("C4-pressure-to-flow-1000lb"), pool, figures)) == [
        "C3-pressure-to-flow-30000lb"]
    assert ids(referenced(bundled.get("Z1-pressure-chirp-zero-flow"), pool, figures)) == [
        "P4-pressure-chirp-flow"]
    assert referenced(bundled.get("S1-speed-chirp"), pool, figures) == []
    without = [e for e in pool if not e.id.startswith("C1")]
    assert referenced(bundled.get("C2-flow-to-pressure-70000lb"), without, figures) == []


#: what the stand-in runs measure (every other metric: 1.0)
VALUES = {"C1-flow-to-pressure-30000lb": 25.0, "C2-flow-to-pressure-70000lb": 70.0}


def _fake_run(calls, catalogue):
    """The tasks' worker, measuring VALUES (healthy runs) and counting each experiment's runs
    (its first seed's record at its first point)."""
    def run_task_item(context, t):
        if t.point == 0 and t.run_seed == 0 and not t.quiet:
            calls.update([t.experiment_id])
        spec = catalogue.get(t.experiment_id)
        metrics = {m.name: Measurement(VALUES.get(t.experiment_id, 1.0), m.unit)
                   for m in spec.metrics}
        return TaskResult(t.experiment_id, t.point, t.run_seed, metrics, HealthMetrics(True),
                          quiet=t.quiet, quiet_apart=t.quiet_apart)
    return run_task_item


@pytest.fixture()
def catalogue_run(monkeypatch, bundled):
    calls = Counter()
    monkeypatch.setattr(runner, "run_task_item", _fake_run(calls, bundled))
    monkeypatch.setattr(runner, "prepare_rig", lambda path, overrides: None)
    import hilqual.timings  # a faked preparation is no measurement of this machine's
    monkeypatch.setattr(hilqual.timings, "record", lambda stage, seconds: None)
    run = CatalogueRun.load(catalogue=None, rig=None, seeds="0,1")
    return run, calls


def test_each_experiment_runs_once(catalogue_run, figures):
    run, calls = catalogue_run
    run.plan({"C1-flow-to-pressure-30000lb", "C2-flow-to-pressure-70000lb", "S1-speed-chirp"})
    c2 = run.outcome("C2-flow-to-pressure-70000lb")  # reads C1: both run
    assert calls == {"C2-flow-to-pressure-70000lb": 1, "C1-flow-to-pressure-30000lb": 1}
    for experiment_id in ("C1-flow-to-pressure-30000lb", "C2-flow-to-pressure-70000lb",
                          "C1-flow-to-pressure-30000lb"):
        run.outcome(experiment_id)
    assert run.outcome("C2-flow-to-pressure-70000lb") is c2
    run.outcome("S1-speed-chirp")
    assert set(calls.values()) == {1} and len(calls) == 3
    # the verdicts run-suite's evaluation gives the same experiments together
    together = evaluate_experiments(run.selected, [r for rs in run.results.values() for r in rs],
                                    figures, seeds=(0, 1), fitted=run.fitted)
    batch = {o.experiment.id: [c.verdict for c in o.criteria] for o in together}
    assert [c.verdict for c in c2.criteria] == batch["C2-flow-to-pressure-70000lb"]
    reference = c2.criteria[1].verdict
    assert reference.expected["greater_than_reference"] == "C1:torque_noise_share_pct"
    assert reference.verdict == "pass"  # 70 > 25


def test_an_unselected_reference_is_not_run(catalogue_run):
    run, calls = catalogue_run
    run.plan({"C2-flow-to-pressure-70000lb"})
    c2 = run.outcome("C2-flow-to-pressure-70000lb")
    assert calls == {"C2-flow-to-pressure-70000lb": 1}
    assert c2.criteria[1].verdict.verdict == "error"  # as run-suite -k C2 says


def test_a_run_that_raises_raises_for_every_item(catalogue_run, monkeypatch):
    run, calls = catalogue_run
    run.plan({"S3-speed-step"})

    def broken(context, task):
        calls.update(["S3-speed-step"])
        raise RuntimeError("the pool died")

    monkeypatch.setattr(runner, "run_task_item", broken)
    for _ in range(2):
        with pytest.raises(RuntimeError, match="the pool died"):
            run.outcome("S3-speed-step")
    assert calls == {"S3-speed-step": 1}


@pytest.mark.parametrize("options, key", [
    ({"seeds": "0,0"}, "--hilqual-seeds"),
    ({"seeds": "none"}, "--hilqual-seeds"),
    ({"jobs": 0}, "--hilqual-jobs"),
])
def test_bad_options(options, key):
    with pytest.raises(InputError) as caught:
        CatalogueRun.load(catalogue=None, rig=None, **{"seeds": None, **options})
    assert caught.value.key == key
