"""A sweep judges each sample as the suite judges a run: under H1 (its figures.toml row), so a
sample that limit-cycles or saturates fails every criterion, whatever its metric reads."""

from __future__ import annotations

import json
import sqlite3

import pytest

from hilqual.metrics.health import HealthMetrics, HealthProblem
from hilqual.qualify.figures import parse_band
from hilqual.sweep import parse_sweep_spec, run_sweep
from hilqual.sweep.task import SampleResult, SweepContext, SweepCriterion, _evaluate

LIMIT_CYCLE = HealthMetrics(False, (HealthProblem(
    "limit_cycle", "pressure_a_pa", "does not decay in the quiet re-run", 4.0, 6.0),))


@pytest.fixture()
def context():
    criterion = SweepCriterion("sweep:settling_time_s", "settling_time_s", "requirement",
                               parse_band({"at_most": 0.05}))
    return SweepContext("", None, "", None, (criterion,), None, "fingerprint")


def _sample(value):
    return SampleResult(0, 0, 0, {}, {}, metrics={"settling_time_s": value})


@pytest.mark.parametrize("health, unfit, verdict", [
    (None, False, "pass"),               # healthy: the band decides
    (HealthMetrics(True), False, "pass"),
    (LIMIT_CYCLE, False, "error"),       # in band, but the loop limit-cycles: no pass
    (LIMIT_CYCLE, True, "pass"),         # expected_unfit: the metrics describe the failure
])
def test_a_sample_that_limit_cycles_is_no_pass(context, health, unfit, verdict):
    result = _sample(0.03)
    _evaluate(context, result, health, unfit)
    assert result.verdicts == {"sweep:settling_time_s": verdict}
    if verdict == "error":
        assert result.reasons["settling_time_s"].startswith("limit cycle: pressure_a_pa")


def test_the_sweeps_pass_probability_counts_an_unhealthy_sample_as_failing(tmp_path):
    """B6 at J = 200: the cap motor's speed tracks within 10 % (4.9 %), but the rod motor is
    held at its torque limit while raising and the stop limit-cycles in the quiet re-run."""
    spec = parse_sweep_spec({
        "experiment": "B6-boom-stop-inertia", "samples": 1, "seed": 0,
        "parameters": {"environment.inertia": {"grid": ["200 kg*m^2"]}},
        "criteria": [{"metric": "speed_tracking_nrmse_b_pct", "band": {"at_most": 10.0}}]})
    run = run_sweep(spec, tmp_path, jobs=1, plots=False)
    connection = sqlite3.connect(tmp_path / "samples.sqlite")
    (metrics, reasons, verdicts), = connection.execute("SELECT metrics, reasons, verdicts FROM samples")
    connection.close()
    assert json.loads(metrics)["speed_tracking_nrmse_b_pct"] < 10.0  # the bare band passes
    assert json.loads(verdicts) == {"sweep:speed_tracking_nrmse_b_pct": "error"}
    assert json.loads(reasons)["speed_tracking_nrmse_b_pct"].startswith("saturated: torque_cmd_a_nm")
    criterion, = run.summary["criteria"]
    assert (criterion["pass"], criterion["error"], criterion["probability"]) == (0, 1, 0.0)
