"""The real-backhoe part of the report, read from results.json.

- ``reference_features`` (schema 2): the features the thesis states for the real John Deere
  4410/47 backhoe (Figs. 57-58, p. 92), each held against the run's metric by
  :func:`hilqual.qualify.features.evaluate_features` in the runner;
- ``reference_comparisons`` (proposed beside schema 2): the run's traces against the
  reference traces of ``reference_data/backhoe/traces`` by
  :func:`hilqual.qualify.comparison.reference_comparisons`; the plot reads the reference CSV
  the record names and the run's trace, and shifts the trace by the recorded ``shift_s``.

Nothing is evaluated here: a run that did not record a part gets a sentence saying so.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hilqual.errors import HilqualError
from hilqual.qualify.features import band_text
from hilqual.qualify.text import format_value
from hilqual.report import series
from hilqual.report.lazytrace import Trace
from hilqual.report.run import finite
from hilqual.report.verdicts import DASH, text_or_dash
from hilqual.units import pa_to_psi

__all__ = ["feature_rows", "reference_part"]

NOT_RECORDED = "not recorded by this run"


def _band(record: dict) -> str:
    band, unit = record.get("band"), str(record.get("unit") or "")
    if isinstance(band, dict):
        try:
            return band_text(band, unit)
        except (KeyError, TypeError, ValueError, IndexError):
            return str(band)
    return text_or_dash(band)


def feature_rows(results: dict) -> tuple[list[dict], str]:
    """``(rows, message)`` of results.json's ``reference_features``."""
    records = results.get("reference_features")
    if not isinstance(records, list):
        return [], (f"Real-backhoe features {NOT_RECORDED} (results.json has no "
                    "reference_features).")
    rows = []
    for r in records:
        if not isinstance(r, dict):
            continue
        unit = str(r.get("unit") or "")
        rows.append({
            "feature": text_or_dash(r.get("feature")), "summary": str(r.get("summary") or ""),
            "quote": str(r.get("quote") or ""), "source": text_or_dash(r.get("source")),
            "thesis": format_value(r.get("value"), unit) if "value" in r else DASH,
            "band": _band(r), "reason": str(r.get("reason") or ""),
            "metric": text_or_dash(r.get("metric")),
            "experiment": text_or_dash(r.get("experiment")),
            "measured": format_value(r.get("measured"), unit),
            "verdict": str(r.get("verdict") or "missing"), "note": str(r.get("note") or "")})
    return rows, ""


def _column_row(c: dict) -> dict:
    rms = c.get("rms_error_pa")
    outside = c.get("funnel_outside_pct")
    passed = c.get("funnel_passed")
    funnel = DASH if passed is None else (
        f"{'inside' if passed else 'outside'}"
        + (f" ({outside:.1f} % of points outside)" if finite(outside) else ""))
    return {"reference_column": text_or_dash(c.get("reference_column")),
            "emulation_column": text_or_dash(c.get("emulation_column")),
            "shift": format_value(c.get("shift_s"), "s"), "nrmse": format_value(c.get("nrmse")),
            "correlation": format_value(c.get("correlation")),
            "rms": format_value(pa_to_psi(rms) if finite(rms) else None, "psi"),
            "funnel": funnel, "error": str(c.get("error") or "")}


def _plot_lines(record: dict, columns: list[dict], trace) -> list[dict]:
    """What the reference plot draws: per column, the reference CSV and the run's trace
    (lazily read :class:`~hilqual.report.lazytrace.Trace`s) and the recorded shift."""
    wanted = [c["reference_column"] for c in columns if not c.get("error")]
    if trace is None or not wanted or not record.get("path"):
        return []
    try:
        ref = Trace(Path(record["path"]), wanted)
    except HilqualError:
        return []
    lines = []
    for c in columns:
        ref_col, emu_col, shift = (c.get("reference_column"), c.get("emulation_column"),
                                   c.get("shift_s"))
        if c.get("error") or ref_col not in ref.shape.columns \
                or emu_col not in trace.shape.columns or not finite(shift):
            continue
        lines.append({"reference_column": ref_col, "emulation_column": emu_col,
                      "reference": ref, "emulation": trace, "shift_s": float(shift),
                      "nrmse": float(c["nrmse"]) if finite(c.get("nrmse")) else np.nan,
                      "correlation": float(c["correlation"]) if finite(c.get("correlation"))
                      else np.nan})
    return lines


def _comparison(record: dict, cmp: dict, frames: dict) -> dict:
    columns = [c for c in cmp.get("columns") or [] if isinstance(c, dict)]
    exp_id = str(cmp.get("experiment") or "")
    lines = _plot_lines(record, columns, frames.get(exp_id))
    name = str(record.get("reference") or "")
    return {"reference": name, "kind": str(record.get("kind") or ""), "experiment": exp_id,
            "error": str(cmp.get("error") or ""), "rows": [_column_row(c) for c in columns],
            "plots": [series.reference_plot(name, exp_id, lines)] if lines else []}


def reference_part(results: dict, frames: dict) -> dict:
    """References, refused references and comparisons of ``reference_comparisons``
    (``frames``: experiment id -> its :class:`~hilqual.report.lazytrace.Trace` or None)."""
    records = results.get("reference_comparisons")
    out = {"references": [], "problems": [], "comparisons": [], "message": ""}
    if not isinstance(records, list):
        out["message"] = (f"Comparisons with reference traces {NOT_RECORDED} (results.json "
                          "has no reference_comparisons).")
        return out
    for record in records:
        if not isinstance(record, dict):
            continue
        if record.get("problem"):
            out["problems"].append({"name": text_or_dash(record.get("reference")),
                                    "message": str(record["problem"])})
            continue
        out["references"].append({
            "name": text_or_dash(record.get("reference")), "kind": str(record.get("kind") or ""),
            "source": text_or_dash(record.get("source")),
            "licence": text_or_dash(record.get("licence")),
            "figure": str(record.get("figure") or ""),
            "description": str(record.get("description") or ""),
            "rows": text_or_dash(record.get("rows")),
            "experiments": [str(e) for e in record.get("experiments") or []]})
        for cmp in record.get("comparisons") or []:
            if isinstance(cmp, dict):
                out["comparisons"].append(_comparison(record, cmp, frames))
    return out
