"""The typed results of a run (:class:`hilqual.results.Results`) from its outcomes.

:func:`build_results` assembles a draft in the shape of schema 2 (every entry as the
evaluation gives it), lets the parts written elsewhere add theirs (the reference features,
the linear analyses, the trace comparisons), then types it: each derived copy of a fact is
dropped (:func:`hilqual.results.upgrade`) and the model checked.  :mod:`hilqual.results`
writes results.json and junit.xml from the model.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable, Sequence

from hilqual._git import git_commit
from hilqual.results import Results, results_from_document
from hilqual.suite.verdicts import Outcome

__all__ = ["experiment_entry", "build_results", "clean"]

#: the shape of the draft (:func:`build_results`)
DRAFT_SCHEMA = 2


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
             "options": dict(spec.options),
             "settings": spec.typed_options.model_dump(mode="json"), "per_seed": per_seed}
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


def build_results(outcomes: Sequence[Outcome], *, run_id: str, started_at: str,
                  finished_at: str, seeds: Sequence[int], rig: dict, catalogue: dict,
                  version: str, run_dir: Path, regressions: list[dict],
                  baseline: dict | None, strict: bool, exit_code: int,
                  citations: list[dict] | None = None,
                  reference_features: list[dict] | None = None,
                  complete: Sequence[Callable[[dict], Any]] = ()) -> Results:
    """The typed results of the run.

    ``complete``: functions that each add their part to the draft (a dict in the shape of
    schema 2, :func:`hilqual.results.schema2`) before it is typed.
    """
    document = {
        "schema": DRAFT_SCHEMA, "hilqual_version": version, "git_commit": git_commit() or None,
        "run_id": run_id, "started_at": started_at, "finished_at": finished_at,
        "seeds": list(seeds), "rig": rig, "catalogue": catalogue,
        "gate": {"verdict": "pass" if exit_code == 0 else "fail", "exit_code": exit_code,
                 "strict": strict, "regressions": regressions, "baseline": baseline},
        "summary": {},  # the draft's: what is written here is derived in schema 3
        "citations": citations or [],
        "reference_features": reference_features or [],
        "experiments": [experiment_entry(o, run_dir) for o in outcomes],
    }
    document = clean(document)
    for add in complete:
        add(document)
    return results_from_document(clean(document))


