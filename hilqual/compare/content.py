"""What a comparison of run folders says: the runs, figure by figure, metric by metric.

Pure reading of what each run wrote (results.json schema 2, tolerant as the report is, via
:func:`hilqual.report.run.load_run`): nothing is evaluated here.  A figure, criterion,
metric or experiment one run has and another has not reads "not in this run" in that run's
column, so every figure of every run is present for all of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from hilqual.errors import HilqualError, InputError
from hilqual.qualify.text import expected_text, format_value
from hilqual.report.content import unit_reader
from hilqual.report.run import RunData, load_run
from hilqual.report.verdicts import DASH, OUTCOME_LABELS, fidelity_view, gate_view, seeds_text

__all__ = ["RunColumn", "Comparison", "compare_runs", "NOT_IN_RUN", "run_label"]

NOT_IN_RUN = "not in this run"
#: one colour per run, the same in every table and plot
RUN_COLORS = ("#1f5fa8", "#e67e22", "#2e8b57", "#7d3c98", "#8c564b", "#17becf")


@dataclass
class RunColumn:
    """One compared run: who it is and its headline."""

    label: str
    color: str
    run: RunData
    meta: dict
    gate: dict
    fidelity: list

    @property
    def short(self) -> str:
        """The label without the adapter (plot legends)."""
        return self.label.replace(f" ({self.meta['adapter']})", "")


@dataclass
class Comparison:
    """Everything the comparison page shows (text only; plots in :mod:`.plots`)."""

    runs: list[RunColumn]
    figures: list[dict]
    experiments: list[dict]
    problems: list[str] = field(default_factory=list)
    plots: dict = field(default_factory=dict)

    @property
    def title(self) -> str:
        return " vs ".join(r.label for r in self.runs)

    def all_plots(self) -> list:
        return [p for ps in self.plots.values() for p in ps]


def run_label(run: RunData, taken: set[str]) -> str:
    """``rig name (adapter)`` and the ``--set`` what-ifs it ran with (``with KEY=VALUE``),
    with the run id when two runs share all of it."""
    rig = run.results.get("rig") if isinstance(run.results.get("rig"), dict) else {}
    label = f"{rig.get('name', '?')} ({rig.get('adapter', 'twin')})" + _what_if(run.results)
    if label in taken:
        label = f"{label} {run.results.get('run_id', run.run_dir.name)}"
    taken.add(label)
    return label


def _what_if(results: dict) -> str:
    """`` with KEY=VALUE, ...`` of the run's ``--set`` overrides (rig and experiment keys)."""
    sets = {}
    for block in (results.get("rig"), results.get("catalogue")):
        overrides = block.get("overrides") if isinstance(block, dict) else None
        if isinstance(overrides, dict):
            sets.update(overrides)
    return (" with " + ", ".join(f"{k}={v}" for k, v in sorted(sets.items()))) if sets else ""


def _column(run: RunData, label: str, color: str) -> RunColumn:
    results = run.results
    rig = results.get("rig") if isinstance(results.get("rig"), dict) else {}
    seeds = results.get("seeds") or [results.get("seed", 0)]
    catalogue = results.get("catalogue") if isinstance(results.get("catalogue"), dict) else {}
    meta = {"run_id": results.get("run_id", run.run_dir.name), "dir": str(run.run_dir),
            "rig": rig.get("name", DASH), "adapter": rig.get("adapter", "twin"),
            "description": rig.get("description") or DASH, "rig_file": rig.get("file", DASH),
            "seeds": ", ".join(str(s) for s in seeds), "started_at": results.get("started_at", DASH),
            "version": results.get("hilqual_version", DASH),
            "partial": "partial run" if catalogue.get("partial") else "full catalogue",
            "experiments": len(run.experiments)}
    return RunColumn(label, color, run, meta, gate_view(results, unit_reader(run)),
                     fidelity_view(results))


def _cell(exp: dict | None, criterion: dict | None, unit: str) -> dict:
    """One run's cell of a criterion row."""
    if exp is None or criterion is None:
        return {"present": False, "measured": NOT_IN_RUN, "outcome": "missing",
                "label": NOT_IN_RUN, "seeds": "", "reason": ""}
    outcome = criterion.get("outcome") or criterion.get("verdict") or "error"
    return {"present": True, "measured": format_value(criterion.get("measured"), unit),
            "outcome": outcome, "label": OUTCOME_LABELS.get(outcome, outcome),
            "seeds": seeds_text(criterion), "reason": str(criterion.get("reason") or "")}


def _health_cell(exp: dict | None) -> dict:
    if exp is None:
        return {"present": False, "measured": NOT_IN_RUN, "outcome": "missing",
                "label": NOT_IN_RUN, "seeds": "", "reason": ""}
    health = exp.get("health") if isinstance(exp.get("health"), dict) else {}
    outcome = health.get("outcome") or health.get("verdict") or (
        "error" if exp.get("error") else "missing")
    reason = health.get("reason") or exp.get("error") or ""
    return {"present": True, "measured": outcome, "outcome": outcome,
            "label": OUTCOME_LABELS.get(outcome, outcome), "seeds": "", "reason": str(reason)}


def _figure_order(runs: list[RunColumn], table) -> list[str]:
    found = {c.get("figure") for col in runs for e in col.run.experiments
             for c in e.get("criteria") or [] if isinstance(c, dict)}
    found.discard(None)
    ordered = [f for f in (table or {}) if f in found]
    return ordered + sorted(found - set(ordered))


def _figure_rows(runs: list[RunColumn], table) -> list[dict]:
    """Figure by figure: each criterion (experiment, metric) with every run's cell."""
    keyed = []
    for col in runs:
        for exp in col.run.experiments:
            for c in exp.get("criteria") or []:
                if isinstance(c, dict) and (exp["id"], c.get("figure"), c.get("metric")) not in keyed:
                    keyed.append((exp["id"], c.get("figure"), c.get("metric")))
    out = []
    order = _figure_order(runs, table)
    if "H1" not in order:
        order.append("H1")
    for figure in order:
        if figure == "H1":
            out.append(_health_figure(runs, table))
            continue
        rows = []
        for exp_id, fig, metric in (k for k in keyed if k[1] == figure):
            cells, expected = [], DASH
            for col in runs:
                exp = next((e for e in col.run.experiments if e["id"] == exp_id), None)
                crit = next((c for c in (exp or {}).get("criteria") or [] if isinstance(c, dict)
                             and c.get("figure") == fig and c.get("metric") == metric), None)
                unit = unit_reader(col.run)(exp_id, metric or "")
                if crit is not None and expected == DASH:
                    expected = expected_text(crit.get("expected"), unit)
                cells.append(_cell(exp, crit, unit))
            rows.append({"experiment": exp_id, "anchor": anchor(exp_id), "metric": metric or DASH,
                         "expected": expected, "cells": cells})
        out.append({"id": figure, **_figure_info(table, figure), "rows": rows})
    return out


def _health_figure(runs: list[RunColumn], table) -> dict:
    """H1 as a figure: one row per experiment, each run's whole-record health."""
    ids = []
    for col in runs:
        ids += [e["id"] for e in col.run.experiments if e["id"] not in ids]
    rows = [{"experiment": exp_id, "anchor": anchor(exp_id), "metric": "whole_record_health",
             "expected": "all hold",
             "cells": [_health_cell(next((e for e in col.run.experiments if e["id"] == exp_id),
                                         None)) for col in runs]} for exp_id in ids]
    return {"id": "H1", **_figure_info(table, "H1"), "rows": rows}


def _figure_info(table, figure_id: str) -> dict:
    try:
        row = table[figure_id]
    except (KeyError, TypeError):
        return {"figure": "", "page": "", "summary": "not in reference_data/thesis/figures.toml",
                "kind": ""}
    page = f"p. {row.page}" if row.page else ""
    return {"figure": row.figure, "page": page, "summary": row.summary, "kind": row.kind}


def _metric_rows(runs: list[RunColumn], exp_id: str) -> list[dict]:
    names: list[str] = []
    for col in runs:
        exp = next((e for e in col.run.experiments if e["id"] == exp_id), None)
        for name in (exp or {}).get("metrics") or {}:
            if name not in names:
                names.append(name)
    rows = []
    for name in names:
        cells = []
        for col in runs:
            exp = next((e for e in col.run.experiments if e["id"] == exp_id), None)
            entry = ((exp or {}).get("metrics") or {}).get(name)
            if exp is None or entry is None:
                cells.append({"value": NOT_IN_RUN, "reason": ""})
                continue
            entry = entry if isinstance(entry, dict) else {"value": entry}
            unit = unit_reader(col.run)(exp_id, name)
            cells.append({"value": format_value(entry.get("value"), unit),
                          "reason": str(entry.get("reason") or "")})
        rows.append({"name": name, "cells": cells})
    return rows


def _experiment_rows(runs: list[RunColumn]) -> list[dict]:
    ids: list[str] = []
    titles: dict[str, str] = {}
    for col in runs:
        for exp in col.run.experiments:
            if exp["id"] not in ids:
                ids.append(exp["id"])
                titles[exp["id"]] = str(exp.get("title") or "")
    out = []
    for exp_id in ids:
        entries = [next((e for e in col.run.experiments if e["id"] == exp_id), None)
                   for col in runs]
        out.append({"id": exp_id, "anchor": anchor(exp_id),
                    "title": titles[exp_id], "health": [_health_cell(e) for e in entries],
                    "errors": [str(e.get("error") or "") if e else "" for e in entries],
                    "metrics": _metric_rows(runs, exp_id), "trace_problems": []})
    return out


def anchor(exp_id: str) -> str:
    """The HTML id of an experiment's section."""
    return "cmp-" + "".join(ch if ch.isalnum() else "-" for ch in exp_id)


def compare_runs(run_dirs) -> Comparison:
    """Read two or more run folders and line them up.

    Raises
    ------
    InputError
        Fewer than two folders, a folder given twice, or a folder without a usable
        results.json (the message names it).
    """
    from hilqual.qualify.figures import load_figures

    dirs = [Path(d) for d in run_dirs]
    if len(dirs) < 2:
        raise InputError("compare needs at least two run folders", key="RUN_DIR")
    resolved = [d.resolve() for d in dirs]
    if len(set(resolved)) != len(resolved):
        raise InputError("a run folder is given twice", key="RUN_DIR")
    runs, taken = [], set()
    for n, directory in enumerate(dirs):
        run = load_run(directory)
        runs.append(_column(run, run_label(run, taken), RUN_COLORS[n % len(RUN_COLORS)]))
    problems = []
    try:
        table = load_figures()
    except HilqualError as exc:
        table, problems = None, [f"reference figures not loaded: {exc}"]
    return Comparison(runs=runs, figures=_figure_rows(runs, table),
                      experiments=_experiment_rows(runs), problems=problems)
