"""A run's trace baselines in its results.json: each experiment's ``trace_baseline`` (what it
compares, how closely) and ``trace_comparisons`` (one entry per trace and signal,
:func:`hilqual.baselines.compare.compare_trace`), and the gate's ``trace_regressions``: every
signal that left its tube.  A trace that leaves its tube fails the gate, strictly, as a
regressed metric does.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

from hilqual.baselines.approved import approved_trace_path, run_traces
from hilqual.baselines.compare import compare_trace, not_compared
from hilqual.baselines.tolerances import BaselineSpec

__all__ = ["add_trace_baselines", "gate_traces", "trace_regressions", "regression_line",
           "CITATION"]

#: the tube's source, cited in results.json when a run compared traces
CITATION = "ModelicaCsvCompare"


def trace_regressions(document: dict, run_dir: Path, folder: Path | None) -> tuple[dict, list]:
    """``({experiment id: entries}, regressions)``: the run's traces against the approved
    ones in ``folder`` (None: nothing compared)."""
    entries: dict[str, list[dict]] = {}
    regressions = []
    for exp, name, path, spec in run_traces(document, run_dir):
        if folder is None:
            found = []
        elif not path.is_file():
            found = [not_compared(name, s, f"this run has no trace file {path.name}")
                     for s in spec.signals]
        else:
            found = compare_trace(path, approved_trace_path(folder, name), spec, name=name)
        entries.setdefault(exp["id"], []).extend(found)
        regressions += [{"experiment": exp["id"], **e} for e in found if e["status"] == "fail"]
    return entries, regressions


def add_trace_baselines(document: dict, run_dir: Path, specs: Mapping[str, BaselineSpec],
                        folder: Path | None) -> list[dict]:
    """Record each experiment's spec, compare its traces with the approved ones in ``folder``
    (None: ``--no-trace-baseline``), write the entries into ``document``; the regressions."""
    for exp in document["experiments"]:
        spec = specs.get(exp["id"])
        exp["trace_baseline"] = spec.to_dict() if spec is not None else None
    entries, regressions = trace_regressions(document, run_dir, folder)
    counts = {"pass": 0, "fail": 0, "not compared": 0}
    for exp in document["experiments"]:
        exp["trace_comparisons"] = entries.get(exp["id"], [])
        for entry in exp["trace_comparisons"]:
            counts[entry["status"]] += 1
    document["gate"]["trace_baseline"] = {
        "folder": None if folder is None else str(folder), "compared":
        counts["pass"] + counts["fail"], "left_tube": counts["fail"],
        "not_compared": counts["not compared"]}
    document["gate"]["trace_regressions"] = regressions
    document["summary"]["trace_regressions"] = len(regressions)
    if counts["pass"] + counts["fail"]:
        from hilqual import citations

        document["citations"] += [e for e in citations.entries([CITATION])
                                  if e not in document["citations"]]
    return regressions


def gate_traces(document: dict, run_dir: Path, experiments, approved: Path | None) -> list[dict]:
    """The run's traces against the approved traces of its rig in the folder ``approved``
    (:func:`~hilqual.baselines.approved.approved_traces_dir`; None: not compared), recorded in
    ``document`` (:func:`add_trace_baselines`); a regression fails the gate (exit 1)."""
    from hilqual.baselines.approved import approved_traces_dir
    from hilqual.baselines.tolerances import baseline_spec

    folder = None if approved is None else approved_traces_dir(document["rig"]["name"], approved)
    specs = {e.id: baseline_spec(e) for e in experiments}
    regressions = add_trace_baselines(document, run_dir, specs, folder)
    if regressions:
        document["gate"].update(verdict="fail", exit_code=1)
        document["summary"]["gate"] = "fail"
    return regressions


def regression_line(entry: dict) -> str:
    """``B6-boom-stop-inertia_p1 pressure_b_pa: leaves its tube at t = 3.612 s (...)``."""
    return f"{entry['trace']} {entry['signal']}: {entry['reason']}"
