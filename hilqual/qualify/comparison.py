"""A run's traces held against the reference traces of ``reference_data/backhoe/traces``.

:func:`reference_comparisons` reads every reference CSV with its provenance sidecar
(:func:`hilqual.qualify.reference.load_reference_trace`), compares each mapped column with
the emulated trace of every experiment the sidecar names (alignment by cross-correlation,
NRMSE, correlation and the tolerance funnel: :func:`hilqual.metrics.compare_traces`), and
returns plain records for results.json (``reference_comparisons``, proposed for schema 2).
A refused reference is a record with its ``problem``.  The report only shows the records and
draws the reference beside the trace shifted by the recorded ``shift_s``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable, Sequence

import pandas as pd

from hilqual.errors import CatalogueError, TraceError
from hilqual.metrics import compare_traces
from hilqual.qualify.features import id_matches
from hilqual.qualify.reference import BACKHOE_DATA, ReferenceTrace, load_reference_trace
from hilqual.traceio import TIME_COLUMN

__all__ = ["REFERENCE_TRACES", "compare_reference", "reference_comparisons"]

#: The repository's reference traces.
REFERENCE_TRACES = BACKHOE_DATA / "traces"


def _column_record(ref_col: str, emu_col: str, **values) -> dict:
    nan = math.nan
    record = {"reference_column": ref_col, "emulation_column": emu_col, "shift_s": nan,
              "nrmse": nan, "correlation": nan, "rms_error_pa": nan, "funnel_outside_pct": nan,
              "funnel_passed": None, "error": ""}
    record.update(values)
    return record


def compare_reference(reference: ReferenceTrace, trace: pd.DataFrame) -> list[dict]:
    """Each mapped column of ``reference`` against the emulated ``trace`` (SI columns).

    Returns one record per column: ``shift_s`` [s] (the emulation is read at
    ``t + shift_s``), ``nrmse`` [1] (RMS error over the reference's range), ``correlation``
    [1], ``rms_error_pa`` [Pa], ``funnel_outside_pct`` [%] and ``funnel_passed`` (None
    without a funnel in the sidecar), and ``error`` ("" or why the column was not compared).
    """
    out = []
    t_ref = reference.frame[TIME_COLUMN].to_numpy(float)
    for ref_col, emu_col in reference.columns.items():
        if emu_col not in trace.columns:
            out.append(_column_record(ref_col, emu_col,
                                      error=f"the emulated trace has no column {emu_col}"))
            continue
        try:
            cmp = compare_traces(t_ref, reference.frame[ref_col].to_numpy(float),
                                 trace[TIME_COLUMN].to_numpy(float),
                                 trace[emu_col].to_numpy(float),
                                 max_shift_s=reference.max_shift_s, funnel=reference.funnel,
                                 unit="Pa", ref_name=ref_col, test_name=emu_col)
        except TraceError as exc:
            out.append(_column_record(ref_col, emu_col, error=str(exc)))
            continue
        fun = cmp.funnel
        out.append(_column_record(
            ref_col, emu_col, shift_s=cmp.shift_s, nrmse=cmp.nrmse, correlation=cmp.correlation,
            rms_error_pa=cmp.rms_error, funnel_outside_pct=fun.outside_pct if fun else math.nan,
            funnel_passed=fun.passed if fun else None))
    return out


def _reference_record(reference: ReferenceTrace) -> dict:
    return {"reference": reference.name, "path": str(reference.path), "kind": reference.kind,
            "source": reference.source, "licence": reference.licence,
            "figure": reference.figure, "description": reference.description,
            "rows": int(len(reference.frame)), "experiments": list(reference.experiments),
            "columns": dict(reference.columns), "problem": "", "comparisons": []}


def reference_comparisons(experiments: Sequence[dict],
                          trace_of: Callable[[str], pd.DataFrame | None],
                          folder: str | Path | None = None) -> list[dict]:
    """Every reference trace of ``folder`` against the experiments its sidecar names.

    Parameters
    ----------
    experiments : list of dict
        Experiment entries of results.json (their ``id`` is used).
    trace_of : callable
        ``trace_of(experiment_id)`` -> the experiment's trace (SI columns, ``time_s``
        first) or None when it has none.
    folder : str or Path, optional
        Default :data:`REFERENCE_TRACES`.

    Returns
    -------
    list of dict
        Per reference CSV (sorted by name): its provenance (``reference``, ``path``,
        ``kind``, ``source``, ``licence``, ``figure``, ``description``, ``rows``,
        ``experiments``, ``columns``), ``problem`` ("" or why it was refused) and
        ``comparisons``: ``[{"experiment", "error", "columns": [per-column records of
        :func:`compare_reference`]}]``.
    """
    folder = Path(REFERENCE_TRACES if folder is None else folder)
    records = []
    for csv in sorted(folder.glob("*.csv")) if folder.is_dir() else []:
        try:
            reference = load_reference_trace(csv)
        except (TraceError, CatalogueError) as exc:
            records.append({"reference": csv.stem, "path": str(csv), "problem": str(exc),
                            "comparisons": []})
            continue
        record = _reference_record(reference)
        for exp in experiments:
            if not any(id_matches(exp.get("id", ""), p) for p in reference.experiments):
                continue
            trace = trace_of(exp["id"])
            if trace is None:
                record["comparisons"].append({"experiment": exp["id"], "columns": [],
                                              "error": "the experiment has no trace"})
                continue
            record["comparisons"].append({"experiment": exp["id"], "error": "",
                                          "columns": compare_reference(reference, trace)})
        records.append(record)
    return records
