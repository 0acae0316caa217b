"""What a report says, gathered once from a run folder, for the HTML page (and its PDF).

:func:`build_content` reads results.json (schema 3 or 2, or 1 for older folders), the traces, the
frequency-response files the run wrote, the reference figures' quotes
(``reference_data/thesis/figures.toml``), the history and the approved traces the run's
trace comparisons name (:mod:`.tubes`), and returns a
:class:`ReportContent` of plain values and :class:`~.plots.Plot` objects.  Nothing is
simulated or evaluated: the gate, the verdicts, the health checks, the real-backhoe features,
the rig's parameters and the citations are the run's own records.  A part that cannot be read
(a missing trace, an unreadable history) becomes a message in its place; a part the run did
not record says so.
"""

from __future__ import annotations

import datetime as _dt
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

import hilqual
from hilqual.errors import HilqualError
from hilqual.qualify.figures import load_figures, metric_unit
from hilqual.report import backhoe, plots, sections, series, tubes
from hilqual.report.run import RunData, finite, load_run, read_history
from hilqual.report.verdicts import (DASH, MARGIN_LEGEND, criterion_row, fidelity_view,
                                     gate_view, text_or_dash)

__all__ = ["ReportContent", "build_content", "MAX_TREND_SERIES"]

#: most (experiment, metric) series drawn as trends
MAX_TREND_SERIES = 12


@dataclass
class ReportContent:
    """Everything the report shows (see the module docstring)."""

    meta: dict
    gate: dict
    fidelity: list[dict]
    verdicts: list[dict]
    configuration: list[dict]
    experiments: list[dict]
    sweeps: list[dict]
    backhoe: dict
    trends: dict
    rig: dict
    citations: dict
    problems: list[str] = field(default_factory=list)
    margin_legend: str = MARGIN_LEGEND
    tubes: dict = field(default_factory=lambda: {"recorded": False, "rows": [], "plots": [],
                                                 "left": 0, "compared": 0, "message": ""})

    def all_plots(self) -> list[plots.Plot]:
        out = [p for e in self.experiments for p in e["plots"]]
        out += [p for e in self.experiments if e.get("linear") for p in e["linear"]["plots"]]
        out += [p for s in self.sweeps for p in s["plots"]]
        out += [p for c in self.backhoe["comparisons"] for p in c["plots"]]
        return out + list(self.trends["plots"]) + list(self.tubes["plots"])


def unit_reader(run: RunData):
    """``unit(experiment_id, metric)``: the unit results.json gives, else the metric's name."""
    by_id = {e["id"]: e for e in run.experiments}

    def unit(exp_id: str, metric: str) -> str:
        entry = (by_id.get(exp_id, {}).get("metrics") or {}).get(metric)
        if isinstance(entry, dict) and entry.get("unit"):
            return str(entry["unit"])
        try:
            return metric_unit(metric)
        except ValueError:
            return ""

    return unit


def _verdict_rows(run: RunData, unit_of) -> tuple[list[dict], list[dict]]:
    """(criterion rows, configuration rows); an experiment in error without criteria gets
    a row of its own."""
    rows, config = [], []
    for exp in run.experiments:
        crits = [c for c in exp.get("criteria") or [] if isinstance(c, dict)]
        if not crits and exp.get("status") in ("fail", "error"):
            rows.append(criterion_row(exp, {
                "figure": ", ".join(exp.get("figures") or []), "metric": DASH,
                "verdict": exp.get("status", "error"),
                "reason": exp.get("error") or "no criteria"}, "", sections.anchor(exp["id"])))
        for c in crits:
            row = criterion_row(exp, c, unit_of(exp["id"], c.get("metric", "")),
                                sections.anchor(exp["id"]))
            (config if row["configuration"] else rows).append(row)
    return rows, config


def build_content(run_dir) -> ReportContent:
    """Gather the report of a run folder (see the module docstring)."""
    run = load_run(run_dir)
    unit_of = unit_reader(run)
    problems: list[str] = []
    try:
        figure_table = load_figures()
    except HilqualError as exc:
        figure_table = None
        problems.append(f"reference figures not loaded: {exc}")
    frames, experiments = {}, []
    for exp in run.experiments:
        frame, trace_error = sections.load_frame(run, exp)
        frames[exp["id"]] = frame
        experiments.append(sections.experiment_section(run, exp, frame, trace_error,
                                                       figure_table, unit_of))
    features, features_message = backhoe.feature_rows(run.results)
    verdicts, configuration = _verdict_rows(run, unit_of)
    return ReportContent(
        meta=_meta(run), gate=gate_view(run.results, unit_of),
        fidelity=fidelity_view(run.results), verdicts=verdicts, configuration=configuration,
        experiments=experiments, sweeps=sections.sweep_groups(run, unit_of),
        backhoe={"features": features, "features_message": features_message,
                 **backhoe.reference_part(run.results, frames)},
        trends=_trends(run, unit_of), rig=_rig(run.results.get("rig")),
        citations=_citations(run.results), problems=problems, tubes=tubes.tube_part(run))


def _trend_series(frame, wanted: "OrderedDict[tuple, str]") -> list[tuple[str, str, str]]:
    """The checked metrics seen in at least two runs, by how much they moved (relative)."""
    scored = []
    grouped = frame.groupby(["experiment", "metric"])
    for (exp_id, metric), unit in wanted.items():
        try:
            rows = grouped.get_group((exp_id, metric))
        except KeyError:
            continue
        if rows["run"].nunique() < 2:
            continue
        values = rows["value"].to_numpy(float)
        spread = float(np.nanmax(values) - np.nanmin(values))
        scale = max(float(np.nanmax(np.abs(values))), 1e-12)
        scored.append((spread / scale, exp_id, metric, unit))
    scored.sort(key=lambda item: -item[0])
    return [(e, m, u) for _, e, m, u in scored[:MAX_TREND_SERIES]]


def _trends(run: RunData, unit_of) -> dict:
    history = read_history(run.run_dir)
    wanted = OrderedDict()
    for exp in run.experiments:
        for c in exp.get("criteria") or []:
            if isinstance(c, dict) and finite(c.get("measured")):
                wanted[(exp["id"], c["metric"])] = unit_of(exp["id"], c["metric"])
    trends = {"message": history.message, "path": str(history.path or ""), "plots": [],
              "runs": 0}
    if history.frame is None or history.frame.empty:
        return trends
    trends["runs"] = int(history.frame["run"].nunique())
    chosen = _trend_series(history.frame, wanted)
    if trends["runs"] < 2:
        trends["message"] = "only one run in the history so far: trends appear from the second"
    elif not chosen:
        trends["message"] = "the history holds none of this run's metrics in two runs yet"
    else:
        trends["message"] = (f"{len(chosen)} of {len(wanted)} checked metrics, those that "
                             f"moved most across the runs first (at most {MAX_TREND_SERIES}); "
                             "every value is in the history.")
        trends["plots"] = series.trend_plots(history.frame, chosen,
                                             str(run.results.get("run_id", "")))
    return trends


def _wall_text(run: RunData) -> str:
    if run.wall_s is None:
        return DASH
    if finite(run.results.get("wall_s")):
        return f"{run.wall_s:.1f} s"
    return f"{run.wall_s:.1f} s (sum of the experiments' wall times)"


def _seeds_text(results: dict) -> str:
    seeds = results.get("seeds")
    if isinstance(seeds, list) and seeds:
        return ", ".join(str(s) for s in seeds)
    return text_or_dash(results.get("seed"))


def _catalogue_text(results: dict) -> str:
    cat = results.get("catalogue")
    if not isinstance(cat, dict):
        return DASH
    scope = "partial" if cat.get("partial") else "full"
    selection = f", selection {cat['selection']}" if cat.get("selection") else ""
    return (f"{text_or_dash(cat.get('directory'))} ({scope}{selection}; sha256 "
            f"{text_or_dash(cat.get('sha256'))})")


def _meta(run: RunData) -> dict:
    r = run.results
    rig = r.get("rig") if isinstance(r.get("rig"), dict) else {}
    return {
        "schema": run.schema, "run_id": text_or_dash(r.get("run_id")),
        "hilqual_version": text_or_dash(r.get("hilqual_version")),
        "report_version": hilqual.__version__, "git_commit": run.git_commit or DASH,
        "rig_name": text_or_dash(rig.get("name")), "adapter": text_or_dash(rig.get("adapter")),
        "rig_description": text_or_dash(rig.get("description")),
        "rig_sha256": text_or_dash(rig.get("sha256")), "seeds": _seeds_text(r),
        "started_at": text_or_dash(r.get("started_at")),
        "finished_at": text_or_dash(r.get("finished_at")), "wall_s": _wall_text(run),
        "catalogue": _catalogue_text(r),
        "generated_at": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "summary": run.summary, "n_experiments": len(run.experiments),
        "run_dir": str(run.run_dir)}


def _rig(entry) -> dict:
    """The rig as results.json recorded it (``rig.parameters``): nothing is reloaded."""
    entry = entry if isinstance(entry, dict) else {}
    overrides = entry.get("overrides") if isinstance(entry.get("overrides"), dict) else {}
    params = entry.get("parameters")
    rows = [{"key": text_or_dash(p.get("key")),
             "value": text_or_dash(p.get("text") or (f"{p['value']:g} {p.get('unit', '')}"
                                                     if finite(p.get("value")) else None)),
             "source": text_or_dash(p.get("source")),
             "fitted_to": ", ".join(str(f) for f in p.get("fitted_to") or []) or DASH}
            for p in params or [] if isinstance(p, dict)]
    message = ""
    if not isinstance(params, list):
        message = "Rig parameters not recorded by this run (results.json has no rig.parameters)."
    elif not params:
        message = (f"This rig ({text_or_dash(entry.get('adapter'))}) has no parameter table: "
                   "it is not a twin rig file.")
    return {"name": text_or_dash(entry.get("name")), "file": text_or_dash(entry.get("file")),
            "adapter": text_or_dash(entry.get("adapter")),
            "description": text_or_dash(entry.get("description")),
            "file_sha256": text_or_dash(entry.get("file_sha256")),
            "overrides": {str(k): str(v) for k, v in overrides.items()},
            "rows": rows, "message": message}


def _citations(results: dict) -> dict:
    given = results.get("citations")
    if not isinstance(given, list):
        return {"rows": [], "message": "Citations not recorded by this run (results.json has "
                                       "no citations)."}
    rows = [{"key": text_or_dash(c.get("key")), "text": text_or_dash(c.get("text"))}
            for c in given if isinstance(c, dict)]
    return {"rows": rows, "message": "" if rows else "The run registered no citation."}
