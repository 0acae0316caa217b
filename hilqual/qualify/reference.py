"""Reference traces from a real rig or machine, with their provenance (``reference_data/backhoe``).

:func:`load_reference_trace` reads one CSV and its ``<name>.provenance.toml`` sidecar
(source, kind measured | digitised | synthetic, licence, SI units per column), validated with
:func:`hilqual.traceio.read_trace`; every problem is a :class:`~hilqual.errors.TraceError`
naming the file.  Used by the measurement of ``compare_reference`` metrics (which refuses
synthetic traces for fidelity verdicts) and by the report.  Layout:
``reference_data/backhoe/README.md``.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from hilqual.columns import column_unit
from hilqual.errors import TraceError
from hilqual.traceio import TIME_COLUMN, read_trace

__all__ = ["BACKHOE_DATA", "TRACE_KINDS", "DEFAULT_MAX_SHIFT_S",
           "ReferenceTrace", "load_reference_trace"]

#: ``reference_data/backhoe`` of the repository.
BACKHOE_DATA = Path(__file__).resolve().parents[2] / "reference_data" / "backhoe"
#: Provenance kinds of a reference trace.
TRACE_KINDS = ("measured", "digitised", "synthetic")
#: Default time-shift search of the alignment [s].
DEFAULT_MAX_SHIFT_S = 0.5

_SIDECAR_KEYS = {"schema", "kind", "source", "licence", "figure", "description", "units",
                 "compare"}
_COMPARE_KEYS = {"experiments", "columns", "max_shift_s", "funnel"}


@dataclass(frozen=True)
class ReferenceTrace:
    """A validated reference trace with its provenance."""

    name: str
    path: Path
    frame: pd.DataFrame = field(repr=False)
    kind: str
    source: str
    licence: str
    units: dict
    figure: str = ""
    description: str = ""
    experiments: tuple[str, ...] = ()
    columns: dict = field(default_factory=dict)
    max_shift_s: float = DEFAULT_MAX_SHIFT_S
    funnel: dict | None = None


def _sidecar_path(csv: Path) -> Path:
    return csv.with_name(csv.stem + ".provenance.toml")


def load_reference_trace(path: str | Path) -> ReferenceTrace:
    """Load one reference CSV and its provenance sidecar (``reference_data/backhoe/README.md``).

    Raises
    ------
    TraceError
        No sidecar, bad sidecar, NaN, non-monotonic time, missing column, units that do
        not match the columns; the message names the file.
    """
    path = Path(path)
    sidecar = _sidecar_path(path)
    if not sidecar.is_file():
        raise TraceError(f"no provenance sidecar {sidecar.name}: every reference trace needs "
                         "one (source, kind, licence, units)", file=str(path))
    meta = _read_sidecar(sidecar, path)
    compare = meta.get("compare", {})
    columns = dict(compare.get("columns", {}))
    needed = [c for c in meta["units"] if c != TIME_COLUMN]
    frame = read_trace(path, columns=needed)
    extra = set(frame.columns) - set(meta["units"])
    if extra:
        raise TraceError(f"column(s) {sorted(extra)} have no unit in {sidecar.name}",
                         file=str(path), key=sorted(extra)[0])
    for ref_col in columns:
        if ref_col not in frame.columns:
            raise TraceError(f"compare.columns names '{ref_col}', not a column of the trace",
                             file=str(sidecar), key=ref_col)
    return ReferenceTrace(
        name=path.stem, path=path, frame=frame, kind=meta["kind"], source=meta["source"],
        licence=meta["licence"], units=dict(meta["units"]), figure=meta.get("figure", ""),
        description=meta.get("description", ""),
        experiments=tuple(compare.get("experiments", ())), columns=columns,
        max_shift_s=float(compare.get("max_shift_s", DEFAULT_MAX_SHIFT_S)),
        funnel=dict(compare["funnel"]) if "funnel" in compare else None)


def _read_sidecar(sidecar: Path, csv: Path) -> dict:
    try:
        meta = tomllib.loads(sidecar.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise TraceError(f"TOML syntax error in {sidecar.name}: {exc}", file=str(csv)) from None
    unknown = set(meta) - _SIDECAR_KEYS
    if unknown:
        raise TraceError(f"unknown key {sorted(unknown)[0]!r} in {sidecar.name}",
                         file=str(csv), key=sorted(unknown)[0])
    for key in ("kind", "source", "licence"):
        if not str(meta.get(key, "")).strip():
            raise TraceError(f"{sidecar.name} needs a non-empty '{key}'", file=str(csv), key=key)
    kind = meta["kind"]
    if kind not in TRACE_KINDS:
        raise TraceError(f"kind must be one of {', '.join(TRACE_KINDS)}, got {kind!r}",
                         file=str(csv), key="kind")
    named_synthetic = "synthetic" in csv.stem.lower()
    if (kind == "synthetic") != named_synthetic:
        raise TraceError("a synthetic trace must say 'synthetic' in its file name, and only a "
                         f"synthetic one may (kind = {kind!r})", file=str(csv), key="kind")
    units = meta.get("units")
    if not isinstance(units, dict) or TIME_COLUMN not in units:
        raise TraceError(f"{sidecar.name} needs a [units] table with '{TIME_COLUMN}'",
                         file=str(csv), key="units")
    for column, unit in units.items():
        expected = _suffix_unit(column)
        if expected is None or unit != expected:
            raise TraceError(f"column '{column}' has unit {unit!r}; its suffix asks for "
                             f"{expected!r} (SI, see reference_data/backhoe/README.md)",
                             file=str(csv), key=f"units.{column}")
    compare = meta.get("compare", {})
    if set(compare) - _COMPARE_KEYS:
        raise TraceError(f"unknown key in [compare]: {sorted(set(compare) - _COMPARE_KEYS)[0]}",
                         file=str(csv), key="compare")
    return meta


def _suffix_unit(column: str) -> str | None:
    """The unit the sidecar must give for a column: its SI unit by the trace contract's
    suffixes (:func:`hilqual.columns.column_unit`), None for a name without one."""
    try:
        return column_unit(column)
    except ValueError:
        return None
