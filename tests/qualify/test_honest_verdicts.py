"""Verdicts over seeds, health, provenance and the requirement rows."""

import os
import re
from pathlib import Path

import pytest

from hilqual.catalogue.loader import load_catalogue, load_experiment
from hilqual.metrics.health import HealthMetrics, HealthProblem
from hilqual.qualify.figures import load_figures
from hilqual.qualify.measure import Measurement
from hilqual.rig import load_rig
from hilqual.suite.runner import TaskResult
from hilqual.suite.session import DEFAULT_CATALOGUE, fitted_by_experiment, parse_seeds
from hilqual.suite.verdicts import evaluate_experiments, gate_failures

REPO = Path(__file__).resolve().parents[2]
OK = REPO / "tests" / "suite" / "data" / "ok"
HEALTHY = HealthMetrics(True)
RINGING = HealthMetrics(False, (HealthProblem("oscillation", "pressure_a_pa", "does not decay",
                                              4.0, 6.0),))


@pytest.fixture(scope="module")
def figures():
    return load_figures()


@pytest.fixture(scope="module")
def chirp(figures):
    return load_experiment(OK / "K3-speed-chirp-short.toml", figures=figures)


def _result(seed, bandwidth, health=HEALTHY):
    metrics = {"bandwidth_90deg_hz": Measurement(bandwidth, "Hz"),
               "torque_share_at_bandwidth_pct": Measurement(55.0, "%")}
    return TaskResult("K3-speed-chirp-short", 0, seed, metrics, health)


def _criterion(outcome, figure):
    return next(c for c in outcome.criteria if c.verdict.figure == figure)


def test_a_criterion_passes_only_when_it_passes_at_every_seed(chirp, figures):
    results = [_result(0, 12.0), _result(1, 9.0), _result(2, 12.5)]
    outcome, = evaluate_experiments([chirp], results, figures, seeds=(0, 1, 2))
    k3 = _criterion(outcome, "K3")
    assert k3.verdict.verdict == "fail" and k3.passed_seeds == "2/3"
    assert k3.verdict.measured == 12.0  # the first seed's value
    assert k3.verdict.reason.startswith("seed 1:")
    assert [v.verdict for _, v in k3.seeds] == ["pass", "fail", "pass"]
    assert k3.required and k3.outcome == "fail" and k3.counted
    assert {f["figure"] for f in gate_failures([outcome])} == {"K3"}


def test_a_failed_health_check_turns_that_seeds_verdicts_into_errors(chirp, figures):
    results = [_result(0, 12.0), _result(1, 12.0, RINGING), _result(2, 12.0)]
    outcome, = evaluate_experiments([chirp], results, figures, seeds=(0, 1, 2))
    for figure in ("K3", "S2"):
        c = _criterion(outcome, figure)
        assert c.verdict.verdict == "error" and c.passed_seeds == "2/3"
        assert "oscillating: pressure_a_pa does not decay (t = 4.00-6.00 s)" in c.verdict.reason
    assert outcome.health.verdict == "fail" and outcome.health.outcome == "fail"
    assert {f["figure"] for f in gate_failures([outcome])} == {"K3", "H1"}


def test_expected_unfit_keeps_the_verdicts_and_makes_h1_an_xfail(figures, tmp_path):
    text = (OK / "K3-speed-chirp-short.toml").read_text().replace(
        'figures = ["K3", "S2"]', 'figures = ["K3", "S2"]\nexpected_unfit = "the words (p. 1)"')
    path = tmp_path / "unfit.toml"
    path.write_text(text)
    unfit = load_experiment(path, figures=figures)
    outcome, = evaluate_experiments([unfit], [_result(0, 12.0, RINGING)], figures, seeds=(0,))
    assert _criterion(outcome, "S2").verdict.verdict == "pass"  # the metrics stand
    assert outcome.health.outcome == "xfail" and not outcome.health.counted
    # a requirement at an expected-unfit experiment: a pass is unexpected and counts
    assert _criterion(outcome, "K3").outcome == "xpass"
    assert {f["figure"] for f in gate_failures([outcome])} == {"K3"}
    healthy, = evaluate_experiments([unfit], [_result(0, 12.0)], figures, seeds=(0,))
    assert healthy.health.outcome == "xpass" and healthy.health.counted


def test_provenance_from_fitted_to(figures):
    catalogue = load_catalogue(DEFAULT_CATALOGUE, figures=figures)
    fitted = fitted_by_experiment(catalogue.experiments, load_rig())
    assert "speed_controller.kp" in fitted["S1-speed-chirp"]["S1"]
    assert "environment.acceleration_filter_cutoff" in fitted["C2-flow-to-pressure-70000lb"]["C2"]
    assert "P5" not in fitted["P5-pressure-staircase-flow"]  # nothing was chosen with P5
    # an environment value a catalogue entry overrides is no longer the fitted one
    c4 = fitted["C4-pressure-to-flow-1000lb"]
    assert all("environment.mass" not in keys for keys in c4.values())


def test_configuration_criteria_are_rig_values_read_back(figures):
    rig_facts = load_experiment(DEFAULT_CATALOGUE / "R1-rig-facts.toml", figures=figures)
    metrics = {spec.name: Measurement(1.0, spec.unit) for spec in rig_facts.metrics}
    outcome, = evaluate_experiments([rig_facts], [TaskResult(rig_facts.id, 0, 0, metrics, HEALTHY)],
                                    figures, seeds=(0,))
    assert {c.provenance for c in outcome.criteria} == {"configuration"}


def test_only_c1_c2_b5_and_z3_are_expected_unfit(figures):
    """The expected_unfit rule (H1's rules in figures.toml): where the thesis itself shows
    the rig failing (C1 and C2, B5, Z3's stair beyond 1400 psi at zero flow), 'Nothing else
    may carry that key.'"""
    catalogue = load_catalogue(DEFAULT_CATALOGUE, figures=figures)
    unfit = {e.id.split("-")[0] for e in catalogue if e.expected_unfit}
    assert unfit == {"C1", "C2", "B5", "Z3"}
    assert "1400 psi is about the limit" in catalogue.get("Z3-pressure-hold-zero-flow").expected_unfit


def test_seeds_on_the_command_line():
    assert parse_seeds(None) == (0, 1, 2)
    assert parse_seeds("3") == (0, 1, 2) and parse_seeds("0,5,7") == (0, 5, 7)
    assert parse_seeds(None, seed=4) == (4,) and parse_seeds("4,") == (4,)
    for bad in ("0", "-1,2", "1,1", "a"):
        with pytest.raises(ValueError, match="--seeds"):
            parse_seeds(bad)


def test_requirement_rows_have_the_definitions_and_the_metrics_they_name(figures):
    for rid in ("K3", "Q1", "Q2", "H1"):
        row = figures[rid]
        assert row.kind == "requirement" and row.requirement is not None
    assert figures["H1"].health
    catalogue = load_catalogue(DEFAULT_CATALOGUE, figures=figures)
    # Q2: the worse motor's NRMSE from the first valve command change to the end of the record
    c3 = catalogue.get("C3-pressure-to-flow-30000lb")
    q2 = c3.metric("speed_tracking_nrmse_worse_motor_pct")
    first_change = min(c3.valve.command.change_times())
    assert q2.window == (first_change, c3.duration)
    assert q2.typed_options.statistic == "nrmse_pct"
    assert {q2.input, *q2.typed_options.pairs[0]} == {"ref_speed_a_rad_s", "ref_speed_b_rad_s",
                                                       "speed_meas_b_rad_s"}
    # Q1: the last half of each stair the rig can hold, relative to the set point
    q1 = catalogue.get("P5-pressure-staircase-flow").metric("steady_state_error_pct")
    assert q1.typed_options.holdable_only and q1.typed_options.settled_share == 0.5
    assert q1.typed_options.statistic == "max_rel_error_pct"
    # K3: -90 deg bandwidth of measured over reference speed (the chirp metric's H1 estimate)
    k3 = catalogue.get("S1-speed-chirp").metric("bandwidth_90deg_hz")
    assert (k3.kind, k3.input, k3.output) == ("chirp", "ref_speed_a_rad_s", "speed_meas_a_rad_s")


@pytest.mark.skipif(not os.environ.get("HILQUAL_REQUIREMENTS_MD"),
                    reason="set HILQUAL_REQUIREMENTS_MD to REQUIREMENTS.md to compare verbatim")
def test_requirement_definitions_are_copied_verbatim(figures):
    """Each cell of REQUIREMENTS.md's table, and each rule paragraph a row carries, word for
    word (the markdown table's escaped pipes read as pipes)."""
    text = Path(os.environ["HILQUAL_REQUIREMENTS_MD"]).read_text(encoding="utf-8")
    for line in text.splitlines():
        match = re.match(r"^\| (K3|Q1|Q2|H1) \| (.*) \|$", line)
        if not match:
            continue
        cells = [c.strip().replace("\\|", "|") for c in match.group(2).split(" | ")]
        r = figures[match.group(1)].requirement
        assert [r.experiment, r.metric, r.pass_when, r.why] == cells
    paragraphs = [p.strip("\n") for p in text.split("\n\n")]
    for rid in ("K3", "Q1", "Q2", "H1"):
        for rule in figures[rid].requirement.rules:
            assert rule in paragraphs
