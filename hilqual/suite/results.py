"""results.json (schema 2, docs/RESULTS.md) and junit.xml of a run, each written atomically.

Both files are written to a temporary file in the run folder, fsynced and renamed into place
(``os.replace``), so an interrupted run never leaves a half-written file.

junit.xml agrees with the gate: a test case *fails* exactly when the gate counts it (a
required verdict -- K3, Q1, Q2, H1, or any fidelity one with ``--strict`` -- that fails,
errs or passes unexpectedly).  Fidelity misses and expected failures are *skipped* with
their reason, so a CI system shows them without counting them; a test case per criterion
and one H1 case per experiment.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Sequence

from hilqual._git import git_commit
from hilqual.fileio import write_atomic
from hilqual.suite.verdicts import HEALTH_FIGURE, Outcome, required_verdicts

__all__ = ["experiment_entry", "build_results", "clean", "write_results", "write_junit",
           "SCHEMA"]

SCHEMA = 2


def clean(value: Any) -> Any:
    """JSON-safe: NaN/inf → None, numpy scalars → float, recursively."""
    if isinstance(value, dict):
        return {k: clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, (int, str)):
        return value
    if isinstance(value, float) or hasattr(value, "dtype"):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def _relative(path: str | None, run_dir: Path) -> str | None:
    if path is None:
        return None
    try:
        return str(Path(path).resolve().relative_to(run_dir.resolve()))
    except ValueError:
        return str(path)


def _metric_entry(spec, outcome: Outcome) -> dict:
    per_seed, reasons, notes, unit = [], [], [], spec.unit
    for seed in outcome.seeds:
        points = [p.metrics.get(spec.name) for p in outcome.at_seed(seed)]
        values = [m.value if m else math.nan for m in points]
        per_seed.append(values[0] if len(values) == 1 else values)
        reasons += [m.reason for m in points if m and m.reason]
        notes += [m.note for m in points if m and m.note]
        unit = next((m.unit for m in points if m), unit)
    entry = {"value": per_seed[0] if per_seed else None, "unit": unit, "kind": spec.kind,
             "input": spec.input, "output": spec.output,
             "window": list(spec.window) if spec.window else None,
             "options": dict(spec.options), "per_seed": per_seed}
    if reasons:
        entry["reason"] = reasons[0]
    if notes:
        entry["note"] = notes[0]
    return entry


def _criterion_entry(c) -> dict:
    out = c.verdict.to_dict()
    out.update({"provenance": c.provenance, "fitted_by": list(c.fitted_by),
                "required": c.required, "counted": c.counted, "outcome": c.outcome,
                "passed_seeds": c.passed_seeds,
                "seeds": [{"seed": s, "measured": v.measured, "verdict": v.verdict,
                           "reason": v.reason, "margin": v.margin} for s, v in c.seeds]})
    return out


def _health_entry(outcome: Outcome, run_dir: Path) -> dict:
    from hilqual.adapters.base import column_unit

    h = outcome.health
    return {"verdict": h.verdict, "outcome": h.outcome, "reason": h.reason,
            "problems": [{**problem.to_dict(), "seed": seed, "point": point}
                         for seed, point, problem in h.problems],
            "seeds": [{"seed": s, "point": p, "verdict": v} for s, p, v in h.runs],
            "decay": [{**check.to_dict(), "unit": column_unit(check.signal), "seed": seed,
                       "point": point} for seed, point, check in h.decay],
            "quiet_traces": [_relative(q.trace, run_dir)
                             for q in sorted(outcome.quiet, key=lambda q: q.point) if q.trace]}


def experiment_entry(outcome: Outcome, run_dir: Path) -> dict:
    """One entry of ``experiments`` in results.json."""
    exp = outcome.experiment
    first = outcome.at_seed(outcome.seeds[0])
    traces = [_relative(p.trace, run_dir) for p in first]
    entry = {
        "id": exp.id, "title": exp.title, "figures": list(exp.figures),
        "status": outcome.status, "error": outcome.error,
        "wall_s": round(sum(p.wall_s for p in [*outcome.points, *outcome.quiet]), 3),
        "expected_unfit": exp.expected_unfit, "health": _health_entry(outcome, run_dir),
        "metrics": {spec.name: _metric_entry(spec, outcome) for spec in exp.metrics},
        "criteria": [_criterion_entry(c) for c in outcome.criteria],
        "trace": traces[0] if traces else None, "trace_seed": outcome.seeds[0],
        "frequency_responses": [{**f, "file": _relative(f["file"], run_dir)}
                                for p in first for f in p.frequency_responses],
    }
    if exp.sweep:
        entry["sweep"] = {k: list(v) for k, v in exp.sweep.items()}
        entry["traces"] = traces
    return entry


def _fidelity(outcomes: Sequence[Outcome]) -> dict:
    """Criterion counts by provenance (fidelity criteria only; requirements gate apart)."""
    score = {k: {"pass": 0, "fail": 0, "error": 0, "total": 0}
             for k in ("predicted", "fitted", "configuration", "user")}
    for o in outcomes:
        for c in o.criteria:
            if c.verdict.kind == "requirement":
                continue
            bucket = score[c.provenance]
            bucket[c.verdict.verdict] += 1
            bucket["total"] += 1
    return score


def build_results(outcomes: Sequence[Outcome], *, run_id: str, started_at: str,
                  finished_at: str, seeds: Sequence[int], rig: dict, catalogue: dict,
                  version: str, run_dir: Path, regressions: list[dict], counted: list[dict],
                  baseline: dict | None, strict: bool, exit_code: int,
                  citations: list[dict] | None = None,
                  reference_features: list[dict] | None = None) -> dict:
    """The whole results.json document (schema 2)."""
    verdicts = [c.verdict for o in outcomes for c in o.criteria]
    summary = {k: sum(v.verdict == k for v in verdicts) for k in ("pass", "fail", "error")}
    summary["experiments"] = {k: sum(o.status == k for o in outcomes)
                              for k in ("pass", "fail", "error")}
    summary["required_failed"] = counted
    summary["regressions"] = regressions
    summary["baseline"] = baseline["run_id"] if baseline else None
    summary["gate"] = "pass" if exit_code == 0 else "fail"
    document = {
        "schema": SCHEMA, "hilqual_version": version, "git_commit": git_commit() or None,
        "run_id": run_id,
        "started_at": started_at, "finished_at": finished_at, "seeds": list(seeds),
        "seed": seeds[0], "rig": rig, "catalogue": catalogue,
        "gate": {"verdict": summary["gate"], "exit_code": exit_code, "strict": strict,
                 "required": required_verdicts(outcomes), "counted": counted,
                 "regressions": regressions, "baseline": baseline},
        "fidelity": _fidelity(outcomes),
        "summary": summary,
        "citations": citations or [],
        "reference_features": reference_features or [],
        "experiments": [experiment_entry(o, run_dir) for o in outcomes],
    }
    return clean(document)


def write_results(document: dict, run_dir: Path, *, no_links: bool = False) -> Path:
    path = Path(run_dir) / "results.json"
    write_atomic(path, json.dumps(document, indent=2, ensure_ascii=False) + "\n",
                 no_links=no_links)
    return path


def _case(suite, classname: str, name: str, state: str, message: str, counts: dict) -> None:
    case = ET.SubElement(suite, "testcase", classname=classname, name=name)
    counts["tests"] += 1
    if state == "failure":
        counts["failures"] += 1
        ET.SubElement(case, "failure", message=message)
    elif state == "skipped":
        counts["skipped"] += 1
        ET.SubElement(case, "skipped", message=message)
    else:
        ET.SubElement(case, "system-out").text = message


def _state(counted: bool, outcome: str) -> str:
    if counted:
        return "failure"
    return "pass" if outcome == "pass" else "skipped"


def _close(suite, counts: dict, totals: dict) -> None:
    """A test suite's counts as its attributes, added to the totals."""
    for k, v in counts.items():
        suite.set(k, str(v))
        totals[k] += v


_TRACE_STATES = {"pass": "pass", "fail": "failure", "not compared": "skipped"}


def _trace_suite(root, document: dict, totals: dict) -> None:
    """One case per compared signal (hilqual.baselines): a signal that left its tube fails,
    one that could not be compared is skipped with the reason."""
    entries = [(exp["id"], e) for exp in document["experiments"]
               for e in exp.get("trace_comparisons") or []]
    if not (document["gate"].get("trace_baseline") or {}).get("compared"):
        return  # nothing approved to compare with: no case to show
    suite = ET.SubElement(root, "testsuite", name="trace baselines")
    counts = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
    for exp_id, e in entries:
        _case(suite, exp_id, f"{e['trace']}: {e['signal']} [tube]", _TRACE_STATES[e["status"]],
              f"[{e['status']}] {e['reason']}", counts)
    _close(suite, counts, totals)


def write_junit(document: dict, run_dir: Path, *, no_links: bool = False) -> Path:
    """junit.xml: a test suite per experiment, a test case per criterion and one for H1.

    A case fails exactly when the gate counts it; fidelity misses and expected failures
    (xfail) are skipped with their reason (see the module docstring).  A suite "trace
    baselines" holds a case per compared trace signal: failed when it left its tube.
    """
    root = ET.Element("testsuites", name="hilqual", tests="0", failures="0", errors="0",
                      skipped="0")
    totals = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
    for exp in document["experiments"]:
        suite = ET.SubElement(root, "testsuite", name=exp["id"], time=str(exp["wall_s"]))
        counts = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
        for c in exp["criteria"]:
            message = (f"[{c['outcome'] or c['verdict']}, {c['provenance']}, "
                       f"{c['passed_seeds']} seeds] measured {c['measured']}, expected "
                       f"{c['expected']}: {c['reason']}")
            _case(suite, exp["id"], f"{c['figure']}:{c['metric']} [{c['kind']}]",
                  _state(c["counted"], c["outcome"] or c["verdict"]), message, counts)
        health = exp["health"]
        counted = health["outcome"] in ("fail", "error", "xpass")
        _case(suite, exp["id"], f"{HEALTH_FIGURE}:whole_record_health [requirement]",
              _state(counted, health["outcome"]), f"[{health['outcome']}] {health['reason']}",
              counts)
        _close(suite, counts, totals)
    regressions = document["gate"]["regressions"]
    if regressions:  # the gate counts every regression: each is a failing case
        suite = ET.SubElement(root, "testsuite", name="regressions")
        counts = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
        for r in regressions:
            _case(suite, "regressions", f"{r['experiment']}[{r['point']}] seed {r['seed']}: "
                  f"{r['metric']}", "failure", r["reason"], counts)
        _close(suite, counts, totals)
    _trace_suite(root, document, totals)
    history = document["gate"].get("history") or {}
    if history.get("error"):  # a run that could not be recorded fails the gate: say so here
        suite = ET.SubElement(root, "testsuite", name="history")
        counts = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
        _case(suite, "history", f"recorded in {history.get('file')}", "failure",
              history["error"], counts)
        _close(suite, counts, totals)
    for k, v in totals.items():
        root.set(k, str(v))
    path = Path(run_dir) / "junit.xml"
    write_atomic(path, ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n",
                 no_links=no_links)
    return path
