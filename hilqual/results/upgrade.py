"""Schema 2 of results.json to schema 3 and back (docs/RESULTS.md: what changed).

Schema 2 stored several facts twice (``summary`` beside ``gate``, ``seed`` beside ``seeds``,
``gate.required``/``counted`` beside the experiments' criteria, a metric's ``value`` beside
``per_seed``, ...).  :func:`upgrade` drops every copy that schema 3 derives; :func:`schema2`
writes the derived facts back into the schema-2 shape, for readers that walk that dict.
"""

from __future__ import annotations

import copy
from typing import Any

from hilqual.results.model import Results

__all__ = ["upgrade", "schema2"]

_TOP = ("seed", "summary", "fidelity")
_GATE = ("exit_code", "required", "counted", "trace_regressions")
_CRITERION = ("measured", "passed_seeds", "counted")


def _experiment(entry: dict) -> dict:
    out = {k: v for k, v in entry.items() if k not in ("trace", "trace_seed")}
    if "traces" not in entry:
        out["traces"] = [entry["trace"]] if entry.get("trace") else []
    if isinstance(out.get("metrics"), dict):
        out["metrics"] = {name: ({k: v for k, v in m.items() if k != "value"}
                                 if isinstance(m, dict) else m)
                          for name, m in out["metrics"].items()}
    if isinstance(out.get("criteria"), list):
        out["criteria"] = [({k: v for k, v in c.items() if k not in _CRITERION}
                            if isinstance(c, dict) else c) for c in out["criteria"]]
    return out


def upgrade(document: dict) -> dict:
    """A schema-2 document as schema 3 (a new dict; ``document`` is not changed)."""
    out = {k: v for k, v in document.items() if k not in _TOP}
    out["schema"] = 3
    gate = document.get("gate")
    if isinstance(gate, dict):
        out["gate"] = {k: v for k, v in gate.items() if k not in _GATE}
        traces = gate.get("trace_baseline")
        out["gate"]["trace_baseline"] = {"folder": traces.get("folder")
                                         if isinstance(traces, dict) else None}
    if isinstance(document.get("experiments"), list):
        out["experiments"] = [_experiment(e) if isinstance(e, dict) else e
                              for e in document["experiments"]]
    return out


def _dump(model) -> Any:
    return model.model_dump(mode="json", by_alias=True)


def _criterion2(c) -> dict:
    return {**_dump(c), "measured": c.measured, "passed_seeds": c.passed_seeds,
            "counted": c.counted}


def _experiment2(results: Results, e) -> dict:
    out = _dump(e)
    out.pop("traces")
    for key in ("sweep", "trace_baseline", "linear_analysis", "notes"):
        if out[key] is None:
            out.pop(key)
    if e.sweep is not None:
        out["traces"] = list(e.traces)
    out["trace"], out["trace_seed"] = e.trace, results.seed
    out["metrics"] = {name: {**_dump(m), "value": m.value} for name, m in e.metrics.items()}
    for m, model in zip(out["metrics"].values(), e.metrics.values()):
        for key in ("reason", "note", "settings"):
            if getattr(model, key) is None:
                m.pop(key)
    out["criteria"] = [_criterion2(c) for c in e.criteria]
    return out


def schema2(results: Results) -> dict:
    """The schema-2 shape of ``results``: every derived fact written out again."""
    out = results.document()
    out["schema"], out["seed"] = 2, results.seed
    for key in ("wall_s", "reference_comparisons"):
        if out[key] is None:
            out.pop(key)
    if out["rig"]["traces"] is None:
        out["rig"].pop("traces")
    gate = results.gate
    required = [_dump(r) for r in results.required]
    counted = [r for r in required if r["counted"]]
    trace_regressions = results.trace_regressions
    out["gate"].update(exit_code=gate.exit_code, required=required, counted=counted,
                       trace_regressions=trace_regressions,
                       trace_baseline={**_dump(gate.trace_baseline),
                                       **_dump(results.trace_counts)})
    summary = results.summary
    out["summary"] = {**_dump(summary.criteria), "experiments": _dump(summary.experiments),
                      "required_failed": counted, "regressions": out["gate"]["regressions"],
                      "baseline": gate.baseline.run_id if gate.baseline else None,
                      "gate": gate.verdict, "trace_regressions": len(trace_regressions)}
    out["fidelity"] = {k: {**_dump(v), "total": v.pass_ + v.fail + v.error}
                       for k, v in results.fidelity.items()}
    out["experiments"] = [_experiment2(results, e) for e in results.experiments]
    return copy.deepcopy(out)
