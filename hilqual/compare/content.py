"""What a comparison of run folders says: the runs, figure by figure, metric by metric.

Pure reading of what each run wrote: its typed results (results.json schema 3, or 2, read by
:func:`hilqual.report.run.load_run` through :mod:`hilqual.results`); nothing is evaluated
here.  A figure, criterion,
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
from hilqual.report.verdicts import DASH, OUTCOME_LABELS, fidelity_view, gate_view
from hilqual.results import Criterion, Experiment, Results
from hilqual.units import metric_unit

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
    def results(self) -> Results:
        return self.run.typed

    def experiment(self, exp_id: str) -> Experiment | None:
        return self.run.typed.experiment(exp_id)

    def unit(self, exp_id: str, metric: str) -> str:
        """The unit the run gives a metric, else the one its name's suffix says."""
        exp = self.experiment(exp_id)
        entry = exp.metrics.get(metric) if exp is not None else None
        if entry is not None and entry.unit:
            return entry.unit
        try:
            return metric_unit(metric)
        except ValueError:
            return ""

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
    results = run.typed
    label = f"{results.rig.name} ({results.rig.adapter or 'twin'})" + _what_if(results)
    if label in taken:
        label = f"{label} {results.run_id}"
    taken.add(label)
    return label


def _what_if(results: Results) -> str:
    """`` with KEY=VALUE, ...`` of the run's ``--set`` overrides (rig and experiment keys)."""
    sets = {**results.rig.overrides, **results.catalogue.overrides}
    return (" with " + ", ".join(f"{k}={v}" for k, v in sorted(sets.items()))) if sets else ""


def _column(run: RunData, label: str, color: str) -> RunColumn:
    results = run.typed
    rig = results.rig
    meta = {"run_id": results.run_id, "dir": str(run.run_dir),
            "rig": rig.name, "adapter": rig.adapter or "twin",
            "description": rig.description or DASH, "rig_file": rig.file or DASH,
            "seeds": ", ".join(str(s) for s in results.seeds), "started_at": results.started_at,
            "version": results.hilqual_version,
            "partial": "partial run" if results.catalogue.partial else "full catalogue",
            "experiments": len(results.experiments)}
    return RunColumn(label, color, run, meta, gate_view(run.results, unit_reader(run)),
                     fidelity_view(run.results))


_MISSING_CELL = {"present": False, "measured": NOT_IN_RUN, "outcome": "missing",
                 "label": NOT_IN_RUN, "seeds": "", "reason": ""}


def _cell(criterion: Criterion | None, unit: str) -> dict:
    """One run's cell of a criterion row."""
    if criterion is None:
        return dict(_MISSING_CELL)
    outcome = criterion.outcome or criterion.verdict
    return {"present": True, "measured": format_value(criterion.measured, unit),
            "outcome": outcome, "label": OUTCOME_LABELS.get(outcome, outcome),
            "seeds": f"{criterion.passed_seeds} seeds",
            "reason": criterion.reason}


def _health_cell(exp: Experiment | None) -> dict:
    if exp is None:
        return dict(_MISSING_CELL)
    outcome = exp.health.outcome or exp.health.verdict
    reason = exp.health.reason or exp.error or ""
    return {"present": True, "measured": outcome, "outcome": outcome,
            "label": OUTCOME_LABELS.get(outcome, outcome), "seeds": "", "reason": reason}


def _figure_order(runs: list[RunColumn], table) -> list[str]:
    found = {c.figure for col in runs for e in col.results.experiments for c in e.criteria}
    ordered = [f for f in (table or {}) if f in found]
    return ordered + sorted(found - set(ordered))


def _figure_rows(runs: list[RunColumn], table) -> list[dict]:
    """Figure by figure: each criterion (experiment, metric) with every run's cell."""
    keyed = []
    for col in runs:
        for exp in col.results.experiments:
            for c in exp.criteria:
                if (exp.id, c.figure, c.metric) not in keyed:
                    keyed.append((exp.id, c.figure, c.metric))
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
                exp = col.experiment(exp_id)
                crit = next((c for c in (exp.criteria if exp else [])
                             if c.figure == fig and c.metric == metric), None)
                unit = col.unit(exp_id, metric)
                if crit is not None and expected == DASH:
                    expected = expected_text(crit.expected, unit)
                cells.append(_cell(crit, unit))
            rows.append({"experiment": exp_id, "anchor": anchor(exp_id), "metric": metric or DASH,
                         "expected": expected, "cells": cells})
        out.append({"id": figure, **_figure_info(table, figure), "rows": rows})
    return out


def _health_figure(runs: list[RunColumn], table) -> dict:
    """H1 as a figure: one row per experiment, each run's whole-record health."""
    ids = []
    for col in runs:
        ids += [e.id for e in col.results.experiments if e.id not in ids]
    rows = [{"experiment": exp_id, "anchor": anchor(exp_id), "metric": "whole_record_health",
             "expected": "all hold",
             "cells": [_health_cell(col.experiment(exp_id)) for col in runs]} for exp_id in ids]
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
        exp = col.experiment(exp_id)
        names += [name for name in (exp.metrics if exp else {}) if name not in names]
    rows = []
    for name in names:
        cells = []
        for col in runs:
            exp = col.experiment(exp_id)
            entry = exp.metrics.get(name) if exp is not None else None
            if entry is None:
                cells.append({"value": NOT_IN_RUN, "reason": ""})
                continue
            cells.append({"value": format_value(entry.value, col.unit(exp_id, name)),
                          "reason": entry.reason or ""})
        rows.append({"name": name, "cells": cells})
    return rows


def _experiment_rows(runs: list[RunColumn]) -> list[dict]:
    ids: list[str] = []
    titles: dict[str, str] = {}
    for col in runs:
        for exp in col.results.experiments:
            if exp.id not in ids:
                ids.append(exp.id)
                titles[exp.id] = exp.title
    out = []
    for exp_id in ids:
        entries = [col.experiment(exp_id) for col in runs]
        out.append({"id": exp_id, "anchor": anchor(exp_id),
                    "title": titles[exp_id], "health": [_health_cell(e) for e in entries],
                    "errors": [(e.error or "") if e else "" for e in entries],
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
        results.json (schema 3, or 2 with every key the runner writes; the message names
        it).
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
        if run.typed is None:
            raise InputError("compare reads the results.json the runner writes (schema 3, or 2 "
                             "with every key): run the suite again",
                             file=str(run.run_dir / "results.json"), key="schema")
        runs.append(_column(run, run_label(run, taken), RUN_COLORS[n % len(RUN_COLORS)]))
    problems = []
    try:
        table = load_figures()
    except HilqualError as exc:
        table, problems = None, [f"reference figures not loaded: {exc}"]
    return Comparison(runs=runs, figures=_figure_rows(runs, table),
                      experiments=_experiment_rows(runs), problems=problems)
