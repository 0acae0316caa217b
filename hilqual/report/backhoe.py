"""The real-backhoe reference data (``reference_data/backhoe/``) and the comparison with it.

- :func:`load_features`: the features the thesis states for the real John Deere backhoe
  (Figs. 57-58, p. 92), each with its quote, figure, page and band; unknown keys are errors.
- :func:`load_reference_trace`: one reference CSV and its provenance sidecar
  (``<name>.provenance.toml``), validated with :func:`hilqual.traceio.read_trace`; every
  problem is a :class:`~hilqual.errors.TraceError` naming the file.
- :func:`load_references`: every trace of a folder; a bad one becomes a
  :class:`ReferenceProblem` so the report can show it and render the rest.
- :func:`compare_reference`: the emulated trace against a reference trace, with
  :func:`hilqual.metrics.compare_traces` (alignment by cross-correlation, NRMSE) and
  :func:`hilqual.metrics.funnel_check`.
- :func:`feature_checks`: the features against the emulation's metrics in ``results.json``.

The data layout is documented in ``reference_data/backhoe/README.md``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hilqual._toml import read_toml
from hilqual.errors import CatalogueError, TraceError
from hilqual.metrics import compare_traces
from hilqual.qualify.reference import (
    BACKHOE_DATA,
    TRACE_KINDS,
    ReferenceTrace,
    load_reference_trace,
)
from hilqual.traceio import TIME_COLUMN

__all__ = [
    "BACKHOE_DATA",
    "TRACE_KINDS",
    "Feature",
    "ReferenceTrace",
    "ReferenceProblem",
    "ReferenceComparison",
    "FeatureCheck",
    "load_features",
    "load_reference_trace",
    "load_references",
    "compare_reference",
    "feature_checks",
]

_FEATURE_KEYS = {"id", "figure", "page", "page_note", "quote", "summary", "value", "unit",
                 "band", "reason", "metric", "experiments", "at", "kind"}
_FEATURE_REQUIRED = {"id", "figure", "quote", "summary", "value", "unit", "band", "reason",
                     "metric", "experiments", "kind"}


@dataclass(frozen=True)
class Feature:
    """A feature of the real backhoe as the thesis states it (one ``[[feature]]``)."""

    id: str
    figure: str
    quote: str
    summary: str
    value: float
    unit: str
    band: dict
    reason: str
    metric: str
    experiments: tuple[str, ...]
    kind: str
    page: int | None = None
    page_note: str = ""
    at: dict | None = None

    @property
    def where(self) -> str:
        """Figure and page as a reader cites them."""
        page = f", p. {self.page}" if self.page else (f" ({self.page_note})" if self.page_note
                                                     else "")
        return f"{self.figure}{page}"


@dataclass(frozen=True)
class ReferenceProblem:
    """A reference file that was refused, and why (shown in the report)."""

    name: str
    path: Path
    message: str


@dataclass(frozen=True)
class ReferenceComparison:
    """One reference column against one emulated column (see :func:`compare_reference`)."""

    reference_column: str
    emulation_column: str
    shift_s: float
    nrmse: float
    correlation: float
    rms_error_pa: float
    funnel_outside_pct: float
    funnel_passed: bool | None
    t_ref: np.ndarray = field(repr=False)
    y_ref: np.ndarray = field(repr=False)
    t_emu: np.ndarray = field(repr=False)
    y_emu: np.ndarray = field(repr=False)
    funnel_t: np.ndarray | None = field(default=None, repr=False)
    funnel_lower: np.ndarray | None = field(default=None, repr=False)
    funnel_upper: np.ndarray | None = field(default=None, repr=False)
    error: str = ""


@dataclass(frozen=True)
class FeatureCheck:
    """A real-backhoe feature held against the emulation's metric."""

    feature: Feature
    experiment: str
    measured: float | None
    verdict: str  # pass | fail | missing | context
    note: str = ""


# ------------------------------------------------------------------------------ features
def load_features(path: str | Path | None = None) -> tuple[Feature, ...]:
    """Load ``features.toml`` (default: the repository's); unknown keys are errors.

    Raises
    ------
    CatalogueError
        Syntax error, unknown or missing key, duplicate id; the message names the file.
    """
    path = Path(BACKHOE_DATA / "features.toml" if path is None else path)
    data = read_toml(path, what="backhoe features", error=CatalogueError)
    if data.get("schema") != 1 or set(data) - {"schema", "feature"}:
        raise CatalogueError("expected schema = 1 and [[feature]] tables only", file=str(path))
    features, seen = [], set()
    for n, raw in enumerate(data.get("feature", [])):
        key = f"feature[{n}]"
        unknown = set(raw) - _FEATURE_KEYS
        missing = _FEATURE_REQUIRED - set(raw)
        if unknown or missing:
            problem = (f"unknown key {sorted(unknown)[0]!r}" if unknown
                       else f"missing key {sorted(missing)[0]!r}")
            raise CatalogueError(problem, file=str(path), key=key)
        if raw["id"] in seen:
            raise CatalogueError(f"duplicate feature id {raw['id']!r}", file=str(path), key=key)
        if raw["kind"] not in ("fidelity", "context"):
            raise CatalogueError("kind must be 'fidelity' or 'context'", file=str(path),
                                 key=f"{key}.kind")
        seen.add(raw["id"])
        features.append(Feature(**{**raw, "value": float(raw["value"]),
                                   "experiments": tuple(raw["experiments"])}))
    return tuple(features)


def _in_band(value: float, band: dict) -> bool:
    """``value`` inside a band table of features.toml."""
    if "at_most" in band:
        return value <= band["at_most"]
    if "at_least" in band:
        return value >= band["at_least"]
    if "between" in band:
        low, high = band["between"]
        return low <= value <= high
    if "approx" in band:
        width = band.get("absolute", abs(band["approx"]) * band.get("tolerance", 0.0))
        return abs(value - band["approx"]) <= width
    raise ValueError(f"unknown band {band!r}")


def band_text(band: dict, unit: str) -> str:
    """A band as a reader writes it (``≤ 500 psi``, ``4.7 Hz ± 15 %``)."""
    if "at_most" in band:
        return f"≤ {band['at_most']:g} {unit}"
    if "at_least" in band:
        return f"≥ {band['at_least']:g} {unit}"
    if "between" in band:
        return f"{band['between'][0]:g} … {band['between'][1]:g} {unit}"
    if "absolute" in band:
        return f"{band['approx']:g} ± {band['absolute']:g} {unit}"
    return f"{band['approx']:g} {unit} ± {100 * band.get('tolerance', 0):g} %"


def feature_checks(features, experiments: list[dict]) -> list[FeatureCheck]:
    """Hold each feature against the metric of the experiments it names.

    ``experiments`` are the entries of results.json.  An experiment matches when its id
    starts with one of the feature's figure ids or its ``figures`` name one (R14 is measured
    by ``R1-rig-facts``); with ``at``, the value is read at that sweep point.  A feature no
    experiment measured is reported as ``missing``.
    """
    checks = []
    for feat in features:
        found = False
        for exp in experiments:
            if not any(_id_matches(exp.get("id", ""), p) or p in (exp.get("figures") or [])
                       for p in feat.experiments):
                continue
            metric = (exp.get("metrics") or {}).get(feat.metric)
            if not isinstance(metric, dict):
                continue
            value = metric.get("value")
            if feat.at is not None:
                index = _at_index(exp, feat.at)
                if index is None or not isinstance(value, list) or index >= len(value):
                    continue
                value = value[index]
            elif isinstance(value, list):
                continue
            found = True
            measured = float(value) if isinstance(value, (int, float)) else None
            if feat.kind == "context":
                verdict = "context"
            elif measured is None or not math.isfinite(measured):
                verdict = "missing"
            else:
                verdict = "pass" if _in_band(measured, feat.band) else "fail"
            checks.append(FeatureCheck(feat, exp["id"], measured, verdict))
        if not found:
            checks.append(FeatureCheck(
                feat, "", None, "missing",
                note=f"no experiment {'/'.join(feat.experiments)} with metric {feat.metric} "
                     "in this run"))
    return checks


def _id_matches(exp_id: str, prefix: str) -> bool:
    return exp_id == prefix or exp_id.startswith(prefix + "-") or exp_id.startswith(prefix + "_")


def _numbers(text: Any) -> float | None:
    match = re.search(r"[-+]?\d+(\.\d*)?([eE][-+]?\d+)?", str(text))
    return float(match.group(0)) if match else None


def _at_index(exp: dict, at: dict) -> int | None:
    """Index of the sweep point where ``at['key'] == at['value']`` (numbers compared)."""
    values = (exp.get("sweep") or {}).get(at["key"])
    if not isinstance(values, list):
        return None
    want = _numbers(at["value"])
    for index, text in enumerate(values):
        got = _numbers(text)
        if got is not None and want is not None and math.isclose(got, want, rel_tol=1e-6):
            return index
    return None


# ------------------------------------------------------------------------------ traces
def load_references(folder: str | Path | None = None):
    """Every ``*.csv`` of ``folder`` (default ``reference_data/backhoe/traces``).

    Returns a list of :class:`ReferenceTrace` and :class:`ReferenceProblem` (a refused file
    with its message), sorted by name.
    """
    folder = Path(BACKHOE_DATA / "traces" if folder is None else folder)
    out: list[ReferenceTrace | ReferenceProblem] = []
    for csv in sorted(folder.glob("*.csv")) if folder.is_dir() else []:
        try:
            out.append(load_reference_trace(csv))
        except (TraceError, CatalogueError) as exc:
            out.append(ReferenceProblem(csv.stem, csv, str(exc)))
    return out


def compare_reference(reference: ReferenceTrace, trace: pd.DataFrame
                      ) -> list[ReferenceComparison]:
    """Each mapped column of ``reference`` against the emulated ``trace``.

    The emulated trace is aligned on the reference (cross-correlation within
    ``reference.max_shift_s``), NRMSE and correlation are computed on the overlap, and
    the funnel of the sidecar is checked (:func:`hilqual.metrics.compare_traces`).
    A column that cannot be compared carries its ``error``.
    """
    out = []
    t_ref = reference.frame[TIME_COLUMN].to_numpy(float)
    for ref_col, emu_col in reference.columns.items():
        y_ref = reference.frame[ref_col].to_numpy(float)
        empty = np.array([])
        if emu_col not in trace.columns:
            out.append(ReferenceComparison(ref_col, emu_col, *(math.nan,) * 5, None, t_ref,
                                           y_ref, empty, empty,
                                           error=f"the emulated trace has no column {emu_col}"))
            continue
        t_emu = trace[TIME_COLUMN].to_numpy(float)
        y_emu = trace[emu_col].to_numpy(float)
        try:
            cmp = compare_traces(t_ref, y_ref, t_emu, y_emu, max_shift_s=reference.max_shift_s,
                                 funnel=reference.funnel, unit="Pa", ref_name=ref_col,
                                 test_name=emu_col)
        except TraceError as exc:
            out.append(ReferenceComparison(ref_col, emu_col, *(math.nan,) * 5, None, t_ref,
                                           y_ref, t_emu, y_emu, error=str(exc)))
            continue
        fun = cmp.funnel
        out.append(ReferenceComparison(
            ref_col, emu_col, cmp.shift_s, cmp.nrmse, cmp.correlation, cmp.rms_error,
            fun.outside_pct if fun else math.nan, fun.passed if fun else None,
            t_ref, y_ref, t_emu - cmp.shift_s, y_emu,
            fun.t if fun else None, fun.lower if fun else None, fun.upper if fun else None))
    return out
