"""The metrics of one kind (step, chirp, oscillation) read off a recorded or simulated trace,
as ``hilqual analyze`` gives them.

::

    hilqual analyze TRACE --input COL --output COL --kind step|chirp|oscillation
                    [--band FRACTION] [--t-step SECONDS] [--time COL] [--json]

- ``step``: :func:`hilqual.metrics.step_metrics` of the output, the step time
  from ``--t-step`` or the largest jump of the input, the settling band
  ``--band`` (default 0.02), the steady-state error against the input;
- ``chirp``: :func:`hilqual.metrics.chirp_metrics` (H1 estimate of output over
  input, bandwidths, slope, second-order + delay fit);
- ``oscillation``: :func:`hilqual.metrics.oscillation_metrics` of the output from
  ``--t-step`` (default: the largest jump of the input, or the start).

Prints a table, or with ``--json`` ``{"metrics": {name: {"value": v, "unit": u}}}``
where a nan value is ``null`` and carries ``"reason"``.
"""

from __future__ import annotations

import math

import numpy as np

from hilqual.columns import column_suffix
from hilqual.errors import InputError
from hilqual.metrics import chirp_metrics, oscillation_metrics, step_metrics
from hilqual.metrics.defaults import SETTLING_BAND
from hilqual.metrics.step import detect_step_time

__all__ = ["analyze_trace", "metrics_document", "format_table", "unit_of", "KINDS"]

KINDS = ("step", "chirp", "oscillation")

#: a lab's trace may hold pressures in psi: a suffix beside the SI ones of the trace contract
_PSI_SUFFIX = "_psi"
#: the bare seconds suffix names no unit here: it ends compound units the trace contract does
#: not have (``_pa_s``), and the time column is not a signal analyze measures
_UNLABELLED = ("_s",)


def analyze_trace(t, u, y, *, kind: str, band: float = SETTLING_BAND, t_step: float | None = None,
                  input_name: str = "input", output_name: str = "output"):
    """The metric result of one kind of experiment on arrays ``t`` [s], ``u``, ``y``."""
    names = dict(name=output_name)
    if kind == "step":
        return step_metrics(t, y, u=u, t_step=t_step, band=band, input_name=input_name,
                            unit=unit_of(output_name), **names)
    if kind == "chirp":
        return chirp_metrics(t, u, y, fit=True, input_name=input_name, output_name=output_name)
    if kind == "oscillation":
        start = t_step if t_step is not None else _input_change(t, u)
        return oscillation_metrics(t, y, window=(start, None), **names)
    raise InputError(f"unknown kind '{kind}' (choose from {', '.join(KINDS)})", key="--kind")


def unit_of(column: str) -> str:
    """Unit of a trace column from its suffix, as a reader writes it (``pressure_a_pa`` ->
    ``Pa``, ``torque_a_nm`` -> ``N·m``: :data:`hilqual.columns.COLUMN_SUFFIXES`, and ``_psi``
    -> ``psi``), "" if unknown or ``_s``."""
    if column.endswith(_PSI_SUFFIX):
        return "psi"
    entry = column_suffix(column)
    return "" if entry is None or entry.suffix in _UNLABELLED else entry.symbol


def _input_change(t, u) -> float | None:
    return detect_step_time(t, u) if np.ptp(u) > 0 else None


def metrics_document(result) -> dict:
    """``{"metrics": {name: {"value", "unit"[, "reason"]}}}`` (docs/RESULTS.md's metric entries) of a metric
    result."""
    metrics = {}
    for name, (value, unit) in result.as_metrics().items():
        entry: dict = {"value": value if math.isfinite(value) else None, "unit": unit}
        if entry["value"] is None:
            entry["reason"] = result.reason_for(name) or "not defined for this trace"
        metrics[name] = entry
    return {"metrics": metrics}


def format_table(document: dict) -> str:
    """The metrics of :func:`metrics_document` as an aligned plain-text table."""
    rows = [("metric", "value", "unit")]
    notes = []
    for name, entry in document["metrics"].items():
        value = "nan" if entry["value"] is None else f"{entry['value']:.6g}"
        rows.append((name, value, entry["unit"]))
        if "reason" in entry:
            notes.append(f"  {name}: {entry['reason']}")
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    if notes:
        lines += ["", "nan values:", *notes]
    return "\n".join(lines)
