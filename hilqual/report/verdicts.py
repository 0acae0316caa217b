"""What the report says about verdicts: the gate, the fidelity score, criterion rows, margins.

Pure functions of results.json's plain values in the shape of schema 2 (a schema-3 run is
walked in it, :func:`hilqual.results.schema2`; tolerant of schema 1 and of missing optional
keys, which read "—"): nothing is evaluated here, the runner decided every verdict.

The margin of a criterion (results.json ``margin``, :mod:`hilqual.qualify.criteria`) is a
band-relative number, positive inside; :func:`margin_phrase` writes it as words:

- two-sided band (``between``, ``approx``): inside, the distance to the nearer edge as a
  share of the half-band ("inside, 40 % of the half-band from the edge"; 100 % is the
  centre); outside, the distance beyond the edge in band widths ("outside by 2.3 band
  widths");
- one-sided threshold (``at_least``, ``at_most``, against a reference): the distance as a
  share of the threshold ("inside by 12 % of the threshold"), and from twice the threshold
  as a multiple ("inside by 145 × the threshold"); a threshold of 0 in the metric's unit;
- trend across a sweep: the smallest step in the required direction as a share of the
  largest value.
"""

from __future__ import annotations

from hilqual.qualify.text import expected_text, finite, format_value

__all__ = ["DASH", "OUTCOME_LABELS", "PROVENANCES", "MARGIN_LEGEND", "margin_phrase",
           "criterion_row", "gate_view", "fidelity_view", "seeds_text", "text_or_dash"]

DASH = "—"
#: outcome -> the words shown beside it
OUTCOME_LABELS = {"pass": "pass", "fail": "fail", "error": "error",
                  "xfail": "xfail: expected failure, not counted",
                  "xpass": "xpass: unexpected pass, counted"}
#: provenances of a criterion, in the order the fidelity score shows them
PROVENANCES = ("predicted", "fitted", "configuration", "user")
MARGIN_LEGEND = (
    "Margin, in words: for a two-sided band, inside = the distance to the nearer edge as a "
    "share of the half-band (100 % = at the centre), outside = the distance beyond the edge "
    "in band widths; for a one-sided threshold, the distance as a share of the threshold "
    "(from twice the threshold, as a multiple of it; for a threshold of 0, in the metric's "
    "unit); for a trend, the smallest step in the required direction as a share of the "
    "largest value.")
_ONE_SIDED = ("at_least", "at_most", "less_than_reference", "greater_than_reference")


def text_or_dash(value) -> str:
    """``value`` as text, "—" when it is missing or empty."""
    if value is None or value == "" or value == [] or value == {}:
        return DASH
    return str(value)


def _threshold(expected: dict) -> float | None:
    for key in ("at_least", "at_most"):
        if finite(expected.get(key)):
            return float(expected[key])
    ref = expected.get("reference_value")
    if finite(ref):
        return float(expected.get("factor", 1.0)) * float(ref)
    return None


def _share(value: float) -> str:
    return f"{100 * value:.0f} %" if abs(value) >= 0.01 else f"{100 * value:.2g} %"


def margin_phrase(expected, margin, unit: str = "") -> str:
    """The band-relative ``margin`` (positive inside) in words (see the module docstring).

    Parameters
    ----------
    expected : dict
        The criterion's band as results.json writes it (``{"between": [lo, hi]}`` ...).
    margin : float or None
        results.json ``margin`` [1, band-relative; in the metric's unit for a threshold of 0].
    unit : str
        The metric's unit, for a threshold of 0.
    """
    if not finite(margin):
        return DASH
    m = float(margin)
    where = "inside" if m >= 0 else "outside"
    if not isinstance(expected, dict):
        return f"{where}, {m:+.3g} (band-relative)"
    if "trend" in expected:
        return f"smallest step {_share(m)} of the largest value"
    if "between" in expected:
        if m >= 0:
            return f"inside, {_share(min(m, 1.0))} of the half-band from the edge"
        return f"outside by {abs(m) / 2:.2g} band widths"
    if any(k in expected for k in _ONE_SIDED):
        threshold = _threshold(expected)
        if threshold == 0:
            return f"{where} by {format_value(abs(m), unit)}"
        if abs(m) >= 2:
            return f"{where} by {abs(m):.3g} × the threshold"
        return f"{where} by {_share(abs(m))} of the threshold"
    return f"{where}, {m:+.3g} (band-relative)"


def seeds_text(criterion: dict) -> str:
    """"k/n seeds" of a criterion, from ``passed_seeds`` or its per-seed verdicts."""
    given = criterion.get("passed_seeds")
    if isinstance(given, str) and given:
        return f"{given} seeds"
    seeds = criterion.get("seeds")
    if isinstance(seeds, list) and seeds:
        passed = sum(isinstance(s, dict) and s.get("verdict") == "pass" for s in seeds)
        return f"{passed}/{len(seeds)} seeds"
    return DASH


def _provenance_text(criterion: dict) -> str:
    provenance = criterion.get("provenance")
    if not provenance:
        return DASH
    fitted_by = criterion.get("fitted_by") or []
    if provenance == "fitted" and fitted_by:
        return f"fitted ({', '.join(str(k) for k in fitted_by)})"
    return str(provenance)


def criterion_row(exp: dict, criterion: dict, unit: str, anchor: str) -> dict:
    """A criterion of results.json as a row of the report's tables (text only)."""
    outcome = criterion.get("outcome") or criterion.get("verdict") or "error"
    required = criterion.get("required")
    per_seed = [{"seed": text_or_dash(s.get("seed")),
                 "measured": format_value(s.get("measured"), unit),
                 "verdict": text_or_dash(s.get("verdict")),
                 "margin": margin_phrase(criterion.get("expected"), s.get("margin"), unit),
                 "reason": str(s.get("reason") or "")}
                for s in criterion.get("seeds") or [] if isinstance(s, dict)]
    return {
        "figure": text_or_dash(criterion.get("figure")), "experiment": exp.get("id", DASH),
        "metric": text_or_dash(criterion.get("metric")),
        "measured": format_value(criterion.get("measured"), unit),
        "expected": expected_text(criterion.get("expected"), unit),
        "kind": text_or_dash(criterion.get("kind")),
        "provenance": _provenance_text(criterion),
        "configuration": criterion.get("provenance") == "configuration",
        "required": DASH if required is None else ("required" if required else "not required"),
        "counted": bool(criterion.get("counted")),
        "outcome": outcome, "outcome_label": OUTCOME_LABELS.get(outcome, outcome),
        "seeds": seeds_text(criterion),
        "margin": margin_phrase(criterion.get("expected"), criterion.get("margin"), unit),
        "reason": str(criterion.get("reason") or ""), "per_seed": per_seed, "anchor": anchor}


def _required_row(row: dict, units) -> dict:
    unit = units(row.get("experiment", ""), row.get("metric", ""))
    outcome = row.get("outcome") or "error"
    return {"experiment": text_or_dash(row.get("experiment")),
            "figure": text_or_dash(row.get("figure")),
            "metric": text_or_dash(row.get("metric")),
            "measured": format_value(row.get("measured"), unit),
            "expected": expected_text(row.get("expected"), unit),
            "outcome": outcome, "outcome_label": OUTCOME_LABELS.get(outcome, outcome),
            "reason": str(row.get("reason") or "")}


def _regression_row(row: dict) -> dict:
    point = row.get("point")
    return {"experiment": text_or_dash(row.get("experiment")),
            "metric": text_or_dash(row.get("metric")),
            "where": ", ".join(p for p in (f"point {point}" if point not in (None, 0) else "",
                                            f"seed {row['seed']}" if row.get("seed") is not None
                                            else "") if p) or DASH,
            "change": f"{format_value(row.get('baseline'))} → {format_value(row.get('current'))}",
            "allowed": text_or_dash(row.get("allowed")),
            "direction": text_or_dash(row.get("direction")),
            "reason": str(row.get("reason") or "")}


def _baseline_text(gate: dict, summary: dict) -> str:
    if "baseline" in gate:
        base = gate["baseline"]
        if not base:
            return "no baseline"
        source = f", from the {base['source']}" if base.get("source") else ""
        return (f"run {text_or_dash(base.get('run_id'))} of "
                f"{text_or_dash(base.get('started_at'))}{source}")
    if "baseline" in summary:
        return f"run {summary['baseline']}" if summary["baseline"] else "no baseline"
    return "not recorded"


def gate_view(results: dict, units) -> dict:
    """The headline: the gate verdict, exit code, required verdicts, regressions, baseline.

    ``units(experiment_id, metric)`` gives a metric's unit.  A schema 1 document has only
    ``summary.gate``: the rest reads "not recorded".
    """
    gate = results.get("gate") if isinstance(results.get("gate"), dict) else {}
    summary = results.get("summary") if isinstance(results.get("summary"), dict) else {}
    verdict = gate.get("verdict") or summary.get("gate")
    required = [_required_row(r, units) for r in gate.get("required") or []
                if isinstance(r, dict)]
    health = [r for r in required if r["figure"] == "H1"]
    counted = {(r.get("experiment"), r.get("figure"), r.get("metric"))
               for r in gate.get("counted") or [] if isinstance(r, dict)}
    for row in required:
        row["counted"] = (row["experiment"], row["figure"], row["metric"]) in counted
    regressions = gate.get("regressions", summary.get("regressions"))
    return {
        "verdict": verdict.upper() if isinstance(verdict, str) else "NOT RECORDED",
        "state": verdict if verdict in ("pass", "fail") else "unknown",
        "exit_code": text_or_dash(gate.get("exit_code")),
        "strict": DASH if "strict" not in gate else ("yes" if gate["strict"] else "no"),
        "recorded": bool(gate),
        "required": [r for r in required if r["figure"] != "H1"],
        "health": health,
        "health_counts": {k: sum(r["outcome"] == k for r in health)
                          for k in OUTCOME_LABELS if any(r["outcome"] == k for r in health)},
        "counted": len(gate.get("counted") or []),
        "regressions": None if regressions is None else
        [_regression_row(r) for r in regressions if isinstance(r, dict)],
        "baseline": _baseline_text(gate, summary)}


def fidelity_view(results: dict) -> list[dict]:
    """The fidelity score by provenance: ``[{"provenance", "pass", "fail", "error", "total",
    "text"}]`` in the order of :data:`PROVENANCES` ([] when not recorded)."""
    fidelity = results.get("fidelity")
    if not isinstance(fidelity, dict):
        return []
    rows = []
    for provenance in PROVENANCES:
        counts = fidelity.get(provenance)
        if not isinstance(counts, dict):
            continue
        total = counts.get("total")
        rows.append({"provenance": provenance,
                     **{k: text_or_dash(counts.get(k)) for k in ("pass", "fail", "error")},
                     "total": text_or_dash(total),
                     "text": f"{text_or_dash(counts.get('pass'))}/{text_or_dash(total)}"})
    return rows
