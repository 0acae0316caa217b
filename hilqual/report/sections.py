"""One experiment of results.json as a section of the report, and the sweep groups.

Everything shown is read from the experiment entry (in the shape of schema 2; missing keys
read "—" or "not recorded"), its trace and its frequency-response files; nothing is evaluated here.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from hilqual.errors import HilqualError, InputError
from hilqual.metrics.health import CHECK_LABELS
from hilqual.metrics.defaults import SETTLING_BAND
from hilqual.qualify.features import first_number
from hilqual.qualify.text import format_value
from hilqual.report import plots, series
from hilqual.report.lazytrace import Trace
from hilqual.report.linear import linear_section
from hilqual.report.run import FRF_ARRAYS, RunData, finite, inside, read_frequency_response
from hilqual.report.verdicts import DASH, OUTCOME_LABELS, criterion_row, text_or_dash
from hilqual.units import parse_quantity

__all__ = ["anchor", "experiment_section", "sweep_points", "sweep_groups", "load_frame",
           "load_quiet_frame"]

_HEALTH_MISSING = "health not recorded by this run"


def anchor(exp_id: str) -> str:
    """An HTML id for an experiment id."""
    return "exp-" + "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in exp_id)


def load_frame(run: RunData, exp: dict):
    """``(Trace or None, error text)`` of an experiment's first trace (a
    :class:`~hilqual.report.lazytrace.Trace`: its columns read when a plot is drawn)."""
    path = run.trace_path(exp)
    if path is None:
        return None, ""
    try:
        return Trace(path, plots.TRACE_COLUMNS_USED), ""
    except HilqualError as exc:
        return None, str(exc)


def load_quiet_frame(run: RunData, exp: dict):
    """The quiet re-run's Trace of an experiment's first sweep point (H1's limit-cycle
    check read it), or None when the run has none or it cannot be read."""
    health = exp.get("health") if isinstance(exp.get("health"), dict) else {}
    traces = health.get("quiet_traces") or []
    path = inside(run.run_dir, traces[0]) if traces and isinstance(traces[0], str) else None
    if path is None:
        return None
    try:
        return Trace(path, plots.TRACE_COLUMNS_USED)
    except HilqualError:
        return None


def _seconds(text) -> float | None:
    """``text`` (a quantity such as ``"2 s"``) in seconds, or None: not written, not a
    quantity of time (nothing is parsed for a value that is not text or a number)."""
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        return None
    try:
        return parse_quantity(text, "s")
    except (InputError, TypeError, ValueError):
        return None


def _step_settings(metric: dict) -> tuple:
    """(settling band, the one step time [s] or None, StepMetrics field) of a step metric: as
    the metric used them (``settings``, schema 3), else read from its options as written."""
    settings = metric.get("settings")
    if isinstance(settings, dict):
        steps = settings.get("t_step") or []
        return (settings.get("band"), float(steps[0]) if len(steps) == 1 else None,
                str(settings.get("field")))
    options = metric.get("options") if isinstance(metric.get("options"), dict) else {}
    return (options.get("band", SETTLING_BAND), _seconds(options.get("t_step")),
            str(options.get("field", "settling_time_s")))


def step_marks(exp: dict) -> plots.StepMarks:
    """The settling band and settling times the experiment's step metrics recorded."""
    metrics = exp.get("metrics") or {}
    steps = {name: m for name, m in metrics.items()
             if isinstance(m, dict) and m.get("kind") == "step"}
    if not steps:
        named = any("settling" in name for name in metrics)
        return plots.StepMarks(note="The settling band is not drawn: results.json records no "
                                    "step metric options." if named else "")
    bands, settled, columns = [], [], set()
    for name, m in steps.items():
        band, t_step, field = _step_settings(m)
        if finite(band) and band not in bands:
            bands.append(float(band))
        if m.get("output"):
            columns.add(str(m["output"]))
        if "settling" in name and "settling" in field and t_step is not None \
                and finite(m.get("value")):
            settled.append((t_step, float(m["value"]), name))
    note = ("" if len(bands) <= 1 else "The step metrics used different bands (" +
            ", ".join(f"±{100 * b:g} %" for b in bands) + "); the first is drawn.")
    return plots.StepMarks(bands[0] if bands else None, settled, frozenset(columns), note)


def _health(exp: dict, first_seed) -> dict:
    health = exp.get("health")
    if not isinstance(health, dict):
        return {"recorded": False, "verdict": "unknown", "outcome": "unknown",
                "outcome_label": _HEALTH_MISSING, "reason": "", "problems": [], "seeds": DASH,
                "spans": []}
    outcome = health.get("outcome") or health.get("verdict") or "error"
    problems, spans = _problem_rows(health.get("problems") or []), []
    for p in health.get("problems") or []:
        if not isinstance(p, dict):
            continue
        t0, t1 = p.get("t_start_s"), p.get("t_end_s")
        on_trace = p.get("point") in (None, 0) and (first_seed is None or
                                                    p.get("seed") in (None, first_seed))
        if on_trace and finite(t0):
            check = str(p.get("check", "problem"))
            spans.append((float(t0), float(t1) if finite(t1) else float(t0),
                          f"health: {CHECK_LABELS.get(check, check)}"))
    seeds = [s for s in health.get("seeds") or [] if isinstance(s, dict)]
    healthy = sum(s.get("verdict") == "pass" for s in seeds)
    return {"recorded": True, "verdict": text_or_dash(health.get("verdict")),
            "outcome": outcome, "outcome_label": OUTCOME_LABELS.get(outcome, outcome),
            "reason": str(health.get("reason") or ""), "problems": problems,
            "seeds": f"{healthy}/{len(seeds)} seeds healthy" if seeds else DASH,
            "spans": spans}


#: what a criterion's reason says instead of repeating its experiment's health problem
HEALTH_SHOWN_ABOVE = "the record fails H1 (Health, above)"


def _health_named(row: dict, health_reason: str) -> dict:
    """``row`` with the experiment's health problem, which the section shows once above its
    criteria, named instead of repeated (a verdict that errs because its record is unhealthy
    carries that problem as its reason: "seed 0, 1: unstable: ...")."""
    if health_reason and row["outcome"] == "error" and row["reason"].endswith(health_reason):
        row["reason"] = row["reason"][:-len(health_reason)] + HEALTH_SHOWN_ABOVE
    return row


def _problem_rows(problems) -> list[dict]:
    """One row per (check, signal, sweep point, time range) over the seeds: the seeds that
    show it and the first one's reason (each seed's own numbers stay in results.json)."""
    rows: dict[tuple, dict] = {}
    for p in problems:
        if not isinstance(p, dict):
            continue
        t0, t1 = p.get("t_start_s"), p.get("t_end_s")
        check = text_or_dash(p.get("check"))
        row = {"check": CHECK_LABELS.get(check, check), "signal": text_or_dash(p.get("signal")),
               "range": f"{format_value(t0, 's')} … {format_value(t1, 's')}",
               "point": text_or_dash(p.get("point")), "reason": str(p.get("reason") or "")}
        key = (row["check"], row["signal"], row["point"], row["range"])
        seed = text_or_dash(p.get("seed"))
        if key in rows:
            rows[key]["seeds"].append(seed)
        else:
            rows[key] = {**row, "seeds": [seed]}
    out = []
    for row in rows.values():
        seeds = row.pop("seeds")
        row["seed"] = ", ".join(seeds)
        if len(seeds) > 1:
            row["reason"] += f" (at seed {seeds[0]}; the others alike, their numbers in results.json)"
        out.append(row)
    return out


def _frequency_plots(run: RunData, exp: dict) -> list[plots.Plot]:
    """Bode plots of the files the run wrote, or a panel saying why there is none."""
    entries = exp.get("frequency_responses")
    if not isinstance(entries, list):
        if any(name.startswith("bandwidth_") for name in exp.get("metrics") or {}):
            return [plots.message_plot(f"{exp['id']}-bode", "Frequency response",
                                       "No frequency response recorded by this run "
                                       "(results.json has no frequency_responses): the "
                                       "report does not compute one.")]
        return []
    out, drawn, metrics = [], {}, {}   # drawn: what a Bode plot shows -> its index in out
    for n, entry in enumerate(e for e in entries if isinstance(e, dict)):
        path = inside(run.run_dir, entry.get("file"))
        key = f"{exp['id']}-bode-{n}"
        if path is None:
            out.append(plots.message_plot(key, "Frequency response", "The frequency response "
                                          f"of {entry.get('metric', '?')} names no file."))
            continue
        try:
            frf = read_frequency_response(path)
        except HilqualError as exc:
            out.append(plots.message_plot(key, "Frequency response",
                                          f"No frequency response: {exc}"))
            continue
        columns = (str(entry.get("input") or "input"), str(entry.get("output") or "output"))
        shown = (columns, _response_bytes(frf))
        if shown not in drawn:   # the files of several metrics may hold one response
            drawn[shown] = len(out)
            plot = plots.bode_plot(frf, exp["id"], *columns)
            if any(p.key == plot.key for p in out):
                plot = dataclasses.replace(plot, key=f"{plot.key}-{n}")
            out.append(plot)
        metrics.setdefault(drawn[shown], []).append(str(entry.get("metric") or "?"))
    return [_for_metrics(plot, metrics.get(n, [])) for n, plot in enumerate(out)]


def _response_bytes(frf: dict) -> tuple:
    """What a Bode plot of ``frf`` draws (its arrays and bandwidths), comparable."""
    return (tuple(frf[key].tobytes() for key in FRF_ARRAYS),
            repr((frf["bandwidth_90deg_hz"], frf["bandwidth_3db_hz"])))


def _for_metrics(plot: plots.Plot, metrics: list[str]) -> plots.Plot:
    """A Bode plot drawn once for the files of several metrics with the same response says
    which metrics they are."""
    if len(metrics) < 2:
        return plot
    return dataclasses.replace(plot, caption=f"{plot.caption} The same response was recorded "
                               f"for each of the metrics {', '.join(metrics)}.")


def _metric_rows(exp: dict, unit_of) -> list[dict]:
    rows = []
    for name, m in (exp.get("metrics") or {}).items():
        m = m if isinstance(m, dict) else {"value": m}
        unit = unit_of(exp["id"], name)
        per_seed = m.get("per_seed")
        rows.append({"name": name, "value": format_value(m.get("value"), unit),
                     "per_seed": ", ".join(format_value(v, unit) for v in per_seed)
                     if isinstance(per_seed, list) and per_seed else DASH,
                     "kind": text_or_dash(m.get("kind")), "reason": str(m.get("reason") or "")})
    return rows


def _figure_info(figure_table, figure_id: str) -> dict:
    try:
        row = figure_table[figure_id]
    except (KeyError, TypeError):
        return {"id": figure_id, "figure": "", "page": "", "quotes": [], "kind": "",
                "summary": "not in reference_data/thesis/figures.toml"}
    page = f"p. {row.page}" + (f"–{row.page_end}" if row.page_end else "") if row.page else ""
    return {"id": row.id, "figure": row.figure, "page": page, "quotes": list(row.quote),
            "summary": row.summary, "kind": row.kind}


def _plots(run: RunData, exp: dict, frame, health: dict) -> tuple[list, str]:
    try:
        out = [plots.time_trace(frame, exp["id"], step_marks(exp), health["spans"],
                                quiet=load_quiet_frame(run, exp))] \
            if frame is not None and frame.shape.rows else []
    except Exception as exc:  # noqa: BLE001 - one bad trace must not stop the report
        return [], f"plots not drawn: {type(exc).__name__}: {exc}"
    return out + _frequency_plots(run, exp), ""


def experiment_section(run: RunData, exp: dict, frame, trace_error: str, figure_table,
                       unit_of) -> dict:
    """What the report shows of one experiment entry (see the module docstring)."""
    seeds = [s for s in (exp.get("health") or {}).get("seeds") or [] if isinstance(s, dict)]
    health = _health(exp, seeds[0].get("seed") if seeds else None)
    exp_plots, plot_error = _plots(run, exp, frame, health)
    linear = linear_section(exp)
    swept = sweep_points(exp)
    rows = [_health_named(criterion_row(exp, c, unit_of(exp["id"], c.get("metric", "")),
                                        anchor(exp["id"])), health["reason"])
            for c in exp.get("criteria") or [] if isinstance(c, dict)]
    return {
        "id": exp["id"], "anchor": anchor(exp["id"]), "title": str(exp.get("title", "")),
        "status": str(exp.get("status") or "error"), "error": exp.get("error"),
        "notes": str(exp.get("notes") or ""), "wall_s": exp.get("wall_s"),
        "expected_unfit": exp.get("expected_unfit"), "health": health,
        "sweep": {swept[0]: ", ".join(swept[1])} if swept else {},
        "figures": [_figure_info(figure_table, f) for f in exp.get("figures") or []],
        "metrics": _metric_rows(exp, unit_of), "criteria": rows,
        "trace": exp.get("trace"), "trace_error": trace_error or plot_error, "plots": exp_plots,
        "linear": linear}


def sweep_points(exp: dict) -> tuple[str, list[str]] | None:
    """``(key, values as written)`` of a sweep entry (results.json: ``sweep = {key: [...]}``).

    With several keys the runner's points are their cartesian product in file order; the
    report plots against the first key, labelled with every key's value.
    """
    sweep = exp.get("sweep")
    if not isinstance(sweep, dict) or not sweep:
        return None
    keys = list(sweep)
    values = [list(v) if isinstance(v, list) else [v] for v in sweep.values()]
    labels = [[str(v)] for v in values[0]]
    for more in values[1:]:
        labels = [a + [str(b)] for a in labels for b in more]
    if len(keys) == 1:
        return keys[0], [a[0] for a in labels]
    return keys[0], [", ".join(f"{k} = {v}" for k, v in zip(keys, a)) for a in labels]


def _real_point(features: list, exp_id: str, key: str, metric: str) -> dict | None:
    """The real-backhoe value of a reference_features record at a point of this sweep."""
    for r in features:
        at = r.get("at") if isinstance(r, dict) else None
        if (isinstance(at, dict) and r.get("experiment") == exp_id and r.get("metric") == metric
                and at.get("key") == key and finite(r.get("value"))):
            x = first_number(at.get("value"))
            if x is not None:
                return {"x": x, "y": float(r["value"]), "band": r.get("band"),
                        "label": f"real backhoe {r['value']:g} {r.get('unit', '')} "
                                 f"({r.get('source', '')})"}
    return None


def sweep_groups(run: RunData, unit_of) -> list[dict]:
    """The sweeps of the run: each metric across the points, and the traces overlaid."""
    features = run.results.get("reference_features")
    features = features if isinstance(features, list) else []
    out = []
    for exp in run.experiments:
        found = sweep_points(exp)
        if found is None:
            continue
        key, labels = found
        xs = [first_number(label) for label in labels]
        group = []
        for metric, entry in (exp.get("metrics") or {}).items():
            values = entry.get("value") if isinstance(entry, dict) else None
            if not isinstance(values, list) or len(values) != len(xs) or None in xs:
                continue
            pts = [(x, label, float(v) if finite(v) else float("nan"))
                   for x, label, v in zip(xs, labels, values)]
            if len(group) < 4:
                group.append(series.sweep_plot(exp["id"], key, pts, metric,
                                              unit_of(exp["id"], metric),
                                              _real_point(features, exp["id"], key, metric)))
        group += _sweep_trace_plots(run, exp, key, labels)
        out.append({"base_id": exp["id"], "key": key, "anchor": anchor("sweep-" + exp["id"]),
                    "points": labels, "plots": group})
    return out


def _sweep_trace_plots(run: RunData, exp: dict, key: str, labels: list[str]) -> list:
    traced = []
    rels = exp.get("traces") if isinstance(exp.get("traces"), list) else []
    for label, rel in zip(labels, rels):
        path = inside(run.run_dir, rel)
        try:
            traced.append((label, Trace(Path(path), plots.TRACE_COLUMNS_USED)))
        except (HilqualError, TypeError):
            continue
    for column in ("pressure_b_pa", "pressure_a_pa"):
        if len(traced) > 1 and all(column in trace.shape.columns for _, trace in traced):
            return [series.sweep_trace_plot(exp["id"], key, traced, column)]
    return []
