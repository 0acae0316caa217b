"""What a sweep found: metric distributions, pass probabilities, a sensitivity ranking.

- **Distributions**: per metric, the count, missing count, mean, standard deviation and the
  5/50/95 % quantiles of the finite values.
- **Probability of passing** each criterion: k passes out of n samples, with a two-sided
  95 % **Clopper-Pearson** (exact binomial) interval, ``scipy.stats.binomtest(k, n)
  .proportion_ci(method="exact")``.  Exact rather than Wilson because qualification wants a
  guaranteed coverage of at least 95 % (Wilson's coverage dips below nominal for some p),
  and it stays meaningful at k = n — "1000 of 1000 passed" gives p ≥ 0.9963, not 1.  A
  sample whose metric could not be measured (an ``error`` verdict) counts as *not* passing:
  a qualification that cannot be shown is not met.
- **Sensitivity**: per metric, the Spearman rank correlation ρ of each sampled parameter
  with the metric (``scipy.stats.spearmanr`` on the finite pairs), ranked by |ρ|.  Chosen
  over a variance-based (Sobol) index because it works on the plain Monte Carlo samples
  already drawn (Sobol indices need a dedicated Saltelli design of N·(k+2) runs), needs no
  model of the metric, and is robust to the monotone but non-linear effects typical here
  (bandwidth ~ √bulk modulus).  Its limit, stated in the report: it sees monotone effects
  only and attributes correlated-input effects to each input.
"""

from __future__ import annotations

import json
import math
import sqlite3
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from hilqual import store
from hilqual.fileio import write_atomic

__all__ = ["columns", "summary_and_columns", "write_summary", "pass_probability",
           "spearman_ranking", "CONFIDENCE", "SUMMARY_NAME"]

CONFIDENCE = 0.95
SUMMARY_NAME = "summary.json"


def _none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def columns(connection: sqlite3.Connection, parameters: list[str], metrics: list[str] | None = None,
            criteria: list[str] | None = None) -> dict[str, Any]:
    """Arrays of parameter values, metric values (NaN = missing) and verdicts, by sample."""
    index, grid, errors = [], [], 0
    values = {k: [] for k in parameters}
    metric_values: dict[str, list] = {k: [] for k in (metrics or [])}
    verdicts: dict[str, list] = {k: [] for k in (criteria or [])}
    for row in store.iter_rows(connection):
        index.append(row["index"])
        grid.append(row["grid_point"])
        errors += row["error"] is not None
        for k in parameters:
            values[k].append(row["values"].get(k, math.nan))
        for name, value in row["metrics"].items():
            if name not in metric_values:
                metric_values[name] = [math.nan] * (len(index) - 1)
        for name, column in metric_values.items():
            value = row["metrics"].get(name)
            column.append(math.nan if value is None else value)
        for name, column in verdicts.items():
            column.append(row["verdicts"].get(name, "error"))
    return {"index": np.array(index, int), "grid_point": np.array(grid, int), "errors": errors,
            "values": {k: np.array(v, float) for k, v in values.items()},
            "metrics": {k: np.array(v, float) for k, v in metric_values.items()},
            "verdicts": {k: np.array(v, object) for k, v in verdicts.items()}}


def _distribution(values: np.ndarray) -> dict:
    finite = values[np.isfinite(values)]
    out = {"n": int(finite.size), "missing": int(values.size - finite.size)}
    if finite.size:
        q05, q50, q95 = np.quantile(finite, [0.05, 0.5, 0.95])
        out.update(mean=float(finite.mean()), std=float(finite.std(ddof=1)) if finite.size > 1
                   else 0.0, min=float(finite.min()), p05=float(q05), p50=float(q50),
                   p95=float(q95), max=float(finite.max()))
    return out


def pass_probability(passes: int, n: int, confidence: float = CONFIDENCE) -> dict:
    """k of n with its Clopper-Pearson interval: ``{"probability", "ci": [low, high]}``."""
    if n == 0:
        return {"probability": None, "ci": [None, None]}
    interval = stats.binomtest(passes, n).proportion_ci(confidence_level=confidence,
                                                        method="exact")
    return {"probability": passes / n, "ci": [float(interval.low), float(interval.high)]}


def spearman_ranking(parameters: dict[str, np.ndarray], metric: np.ndarray) -> list[dict]:
    """Parameters ranked by |Spearman ρ| with ``metric`` (NaN pairs dropped)."""
    ranking = []
    for name, x in parameters.items():
        keep = np.isfinite(x) & np.isfinite(metric)
        rho = p_value = math.nan
        if keep.sum() >= 3 and np.ptp(x[keep]) > 0 and np.ptp(metric[keep]) > 0:
            result = stats.spearmanr(x[keep], metric[keep])
            rho, p_value = float(result.statistic), float(result.pvalue)
        ranking.append({"parameter": name, "spearman_rho": _none(rho),
                        "p_value": _none(p_value), "n": int(keep.sum())})
    return sorted(ranking, key=lambda r: -abs(r["spearman_rho"] or 0.0))


def _criterion_summary(criterion: dict, verdicts: np.ndarray, grid: np.ndarray,
                       by_grid: bool) -> dict:
    n = int(verdicts.size)
    passes = int(np.sum(verdicts == "pass"))
    entry = {**criterion, "n": n, "pass": passes, "fail": int(np.sum(verdicts == "fail")),
             "error": int(np.sum(verdicts == "error")), **pass_probability(passes, n),
             "ci_method": f"Clopper-Pearson exact, {CONFIDENCE:.0%} two-sided"}
    if by_grid:
        entry["by_grid_point"] = [
            {"grid_point": int(g), **pass_probability(int(np.sum(verdicts[grid == g] == "pass")),
                                                      int(np.sum(grid == g)))}
            for g in np.unique(grid)]
    return entry


def summary_and_columns(connection: sqlite3.Connection, spec, prepared) -> tuple[dict, dict]:
    """The sweep's ``summary.json`` document from every committed sample, and the
    :func:`columns` it was made from (every parameter, metric and criterion; what
    :func:`hilqual.sweep.plots.plot_summary` draws)."""
    from hilqual.units import metric_unit

    parameters = list(spec.parameters)
    criteria = [{"name": c.name, "figure": c.figure, "metric": c.metric, "kind": c.kind,
                 "expected": c.band.expected()} for c in prepared.context.criteria]
    data = columns(connection, parameters, criteria=[c["name"] for c in criteria])
    random_keys = [k for k in spec.random_keys]
    metrics = {}
    for name, values in data["metrics"].items():
        try:
            unit = metric_unit(name)
        except ValueError:
            unit = ""
        metrics[name] = {"unit": unit, **_distribution(values)}
    sensitivity = {name: spearman_ranking({k: data["values"][k] for k in parameters}, values)
                   for name, values in data["metrics"].items()} if parameters else {}
    summary = {
        "schema": 1,
        "experiment": prepared.experiment_id,
        "spec": spec.source,
        "title": spec.title,
        "seed": spec.seed,
        "samples": {"total": spec.total_samples, "done": int(data["index"].size),
                    "errors": int(data["errors"]), "grid_points": spec.grid_size,
                    "per_grid_point": spec.samples},
        "parameters": {k: {"distribution": d.model_dump(mode="json"),
                           "random": k in random_keys} for k, d in spec.parameters.items()},
        "tables": ("calibrated once on the nominal rig (what a lab's controllers carry)"
                   if spec.tables == "nominal" else "calibrated on each sample's rig"),
        "metrics": metrics,
        "criteria": [_criterion_summary(c, data["verdicts"][c["name"]], data["grid_point"],
                                        spec.grid_size > 1) for c in criteria],
        "sensitivity_method": "Spearman rank correlation of each parameter with the metric",
        "sensitivity": sensitivity,
    }
    return summary, data


def write_summary(out: Path, summary: dict) -> Path:
    """Write ``summary.json`` atomically (:func:`hilqual.fileio.write_atomic`)."""
    return write_atomic(out / SUMMARY_NAME, json.dumps(summary, indent=1, allow_nan=False))
