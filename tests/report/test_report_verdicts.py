"""The report's words for verdicts: margins, k/n seeds, the gate and the fidelity score."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hilqual.report.verdicts import (criterion_row, fidelity_view, gate_view, margin_phrase,
                                     seeds_text)

BETWEEN = {"between": [0.25, 0.35]}


@pytest.mark.parametrize("expected, margin, unit, words", [
    (BETWEEN, 0.4, "s", "inside, 40 % of the half-band from the edge"),
    (BETWEEN, 1.0, "s", "inside, 100 % of the half-band from the edge"),   # at the centre
    (BETWEEN, 0.0, "s", "inside, 0 % of the half-band from the edge"),     # on the edge
    (BETWEEN, -4.6, "s", "outside by 2.3 band widths"),
    ({"approx": 11.0, "between": [8.25, 13.75], "tolerance": 0.25}, -0.5, "Hz",
     "outside by 0.25 band widths"),
    ({"at_least": 10.0}, 0.16, "Hz", "inside by 16 % of the threshold"),
    ({"at_most": 500.0}, -0.22, "psi", "outside by 22 % of the threshold"),
    ({"at_least": 0.5}, 144.64, "%", "inside by 145 × the threshold"),      # was "+14464 %"
    ({"at_least": 0.0}, 545.4, "psi", "inside by 545.4 psi"),               # threshold 0
    ({"less_than_reference": "C1:x", "factor": 1.0, "reference_value": 8.0}, 0.25, "",
     "inside by 25 % of the threshold"),
    ({"trend": "decreasing", "along": "environment.inertia"}, 0.1, "Hz",
     "smallest step 10 % of the largest value"),
    (BETWEEN, None, "s", "—"),
    (BETWEEN, math.nan, "s", "—"),
])
def test_margin_phrase(expected, margin, unit, words):
    assert margin_phrase(expected, margin, unit) == words


@given(st.floats(-1e6, 1e6, allow_nan=False),
       st.sampled_from([BETWEEN, {"at_least": 3.0}, {"at_most": -2.0}, {"at_least": 0.0}]))
def test_margin_phrase_says_inside_exactly_when_positive(margin, expected):
    words = margin_phrase(expected, margin, "psi")
    assert words.startswith("inside") == (margin >= 0)
    assert "%" not in words or float(words.split("%")[0].split()[-1]) <= 200  # never "+14464 %"


def test_seeds_text():
    assert seeds_text({"passed_seeds": "2/3"}) == "2/3 seeds"
    assert seeds_text({"seeds": [{"verdict": "pass"}, {"verdict": "fail"}]}) == "1/2 seeds"
    assert seeds_text({}) == "—"


def test_criterion_row_reads_provenance_and_outcome():
    row = criterion_row({"id": "S1-speed-chirp"}, {
        "figure": "S1", "metric": "bandwidth_90deg_hz", "kind": "fidelity",
        "provenance": "fitted", "fitted_by": ["speed_controller.kp"], "required": False,
        "outcome": "xfail", "verdict": "fail", "expected": {"at_least": 10.0}, "measured": 9.0,
        "margin": -0.1, "passed_seeds": "0/3"}, "Hz", "exp-S1")
    assert row["provenance"] == "fitted (speed_controller.kp)"
    assert row["outcome"] == "xfail" and "not counted" in row["outcome_label"]
    assert row["measured"] == "9 Hz" and row["expected"] == "≥ 10 Hz"
    assert row["seeds"] == "0/3 seeds" and row["required"] == "not required"
    assert not row["configuration"]
    bare = criterion_row({"id": "X"}, {}, "", "exp-X")   # schema 1 keys missing
    assert bare["provenance"] == bare["seeds"] == bare["required"] == "—"
    assert bare["outcome"] == "error"


def _unit(exp_id, metric):
    return "Hz" if metric.endswith("_hz") else ""


def test_gate_view_schema_2():
    results = {"gate": {
        "verdict": "fail", "exit_code": 1, "strict": False,
        "required": [
            {"experiment": "S1-speed-chirp", "figure": "K3", "metric": "bandwidth_90deg_hz",
             "outcome": "pass", "measured": 11.6, "expected": {"at_least": 10.0}, "reason": ""},
            {"experiment": "C1-flow", "figure": "H1", "metric": "health", "outcome": "xfail",
             "measured": None, "expected": {}, "reason": "saturated"},
            {"experiment": "B3-raise", "figure": "H1", "metric": "health", "outcome": "fail",
             "measured": None, "expected": {}, "reason": "unstable"}],
        "counted": [{"experiment": "B3-raise", "figure": "H1", "metric": "health"}],
        "regressions": [{"experiment": "S1-speed-chirp", "metric": "bandwidth_90deg_hz",
                         "baseline": 12.4, "current": 11.6, "point": 0, "seed": 1}],
        "baseline": {"run_id": "r7", "started_at": "2026-12-13", "source": "approved"}}}
    gate = gate_view(results, _unit)
    assert gate["verdict"] == "FAIL" and gate["exit_code"] == "1" and gate["strict"] == "no"
    assert [r["figure"] for r in gate["required"]] == ["K3"]
    assert gate["required"][0]["measured"] == "11.6 Hz"
    assert [(r["experiment"], r["outcome"], r["counted"]) for r in gate["health"]] == [
        ("C1-flow", "xfail", False), ("B3-raise", "fail", True)]
    assert gate["health_counts"] == {"fail": 1, "xfail": 1}
    assert gate["regressions"][0]["change"] == "12.4 → 11.6"
    assert gate["regressions"][0]["where"] == "seed 1"
    assert gate["baseline"] == "run r7 of 2026-12-13, from the approved"


@pytest.mark.parametrize("results, verdict, baseline", [
    ({"summary": {"gate": "pass", "baseline": None}}, "PASS", "no baseline"),
    ({"summary": {"gate": "fail", "baseline": "r1"}}, "FAIL", "run r1"),
    ({}, "NOT RECORDED", "not recorded"),
    ({"gate": {"verdict": "pass", "baseline": None}}, "PASS", "no baseline"),
])
def test_gate_view_older_or_partial_documents(results, verdict, baseline):
    gate = gate_view(results, _unit)
    assert gate["verdict"] == verdict and gate["baseline"] == baseline
    assert gate["exit_code"] == "—" and gate["required"] == []


def test_fidelity_view():
    rows = fidelity_view({"fidelity": {
        "predicted": {"pass": 12, "fail": 6, "error": 2, "total": 20},
        "configuration": {"pass": 13, "fail": 0, "error": 0, "total": 13}}})
    assert [(r["provenance"], r["text"]) for r in rows] == [("predicted", "12/20"),
                                                           ("configuration", "13/13")]
    assert fidelity_view({}) == []


def test_health_problems_are_one_row_per_check_and_signal_over_the_seeds():
    """Three seeds failing the same check on the same signal and window: one row naming the
    seeds, not three near-identical ones; another signal or window keeps its own row."""
    from hilqual.report.sections import _problem_rows

    def problem(seed, signal="pressure_a_pa", t0=4.0):
        return {"check": "oscillation", "signal": signal, "t_start_s": t0, "t_end_s": 6.0,
                "seed": seed, "point": 0, "reason": f"does not decay (seed {seed})"}

    rows = _problem_rows([problem(0), problem(1), problem(2), problem(0, "speed_meas_a_rad_s"),
                          problem(1, t0=5.0), "not a problem"])
    assert [(r["signal"], r["seed"]) for r in rows] == [
        ("pressure_a_pa", "0, 1, 2"), ("speed_meas_a_rad_s", "0"), ("pressure_a_pa", "1")]
    assert rows[0]["reason"].startswith("does not decay (seed 0)")
    assert "at seed 0; the others alike" in rows[0]["reason"]
    assert rows[1]["reason"] == "does not decay (seed 0)"


def test_a_criterion_that_errs_on_its_records_health_names_it_instead_of_repeating_it():
    """The section shows the health problem once, above its criteria: an erring criterion
    whose reason is that problem says so; any other reason stays as written."""
    from hilqual.report.sections import HEALTH_SHOWN_ABOVE, _health_named

    health = "unstable: pressure_a_pa does not decay after 3.5 s (t = 4.00-6.00 s)"

    def row(outcome, reason):
        return {"outcome": outcome, "reason": reason}

    assert _health_named(row("error", f"seed 0, 1: {health}"), health)["reason"] == \
        f"seed 0, 1: {HEALTH_SHOWN_ABOVE}"
    for kept in (row("error", "seed 2: metric not computed: no step"),
                 row("fail", f"seed 0: {health}")):
        assert _health_named(dict(kept), health) == kept
    assert _health_named(row("error", "seed 0: x"), "")["reason"] == "seed 0: x"
