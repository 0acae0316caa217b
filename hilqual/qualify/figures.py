"""The reference figures of the thesis as validated, frozen data.

``reference_data/thesis/figures.toml`` holds one ``[[row]]`` per reference figure (R1–R16,
P1–P6, Z1–Z4, S1–S4, F1, C1–C5, B1–B6, K1–K4) plus our requirement rows (Q1, Q2): the
thesis's figure and page, the sentence quoted, the values reported, the kind (fidelity,
requirement, context) and, for quantitative rows, named checks -- a metric, a band with the
reason for it, and a regression tolerance with a direction.  See the header of that file for
every key.  :func:`load_figures` validates it (unknown keys are errors) and returns a
:class:`FigureTable`.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Literal, Mapping

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from hilqual._toml import loads, read_toml_text
from hilqual.errors import CatalogueError
from hilqual.qualify.criteria import (
    DIRECTIONS,
    Approx,
    AtLeast,
    AtMost,
    Band,
    Between,
    GreaterThanReference,
    LessThanReference,
    Trend,
)
from hilqual.units import METRIC_UNITS, metric_unit, parse_any_quantity
from hilqual.paths import FIGURES_FILE, REFERENCE_DATA

__all__ = [
    "REFERENCE_DATA",
    "FIGURES_FILE",
    "METRIC_UNITS",
    "metric_unit",
    "RegressionRule",
    "SweepPoint",
    "Check",
    "Figure",
    "RequirementText",
    "FigureTable",
    "load_figures",
    "parse_band",
]


_ID_RE = re.compile(r"[A-Z][0-9]{1,2}")  # fullmatch: "$" accepts a trailing newline

_BAND_EXAMPLE = ('{approx = 11.0, tolerance = 0.25} | {between = [0.25, 0.35]} | '
                 '{at_least = 10.0} | {at_most = 5.0} | '
                 '{trend = "decreasing", along = "environment.inertia"} | '
                 '{less_than_reference = "C3:frequency_hz", factor = 1.0}')
_ROW_EXAMPLE = ('[[row]] id = "S1", figure = "Fig. 34", page = 55, kind = "fidelity", '
                'summary = "...", quote = "...", [[row.check]] metric = "bandwidth_90deg_hz", '
                'band = {approx = 11.0, tolerance = 0.25}, reason = "...", '
                'regression = {tolerance = 0.1, direction = "higher_is_better"}')


_BAND_KEYS = {
    "approx": (Approx, {"approx": "value", "tolerance": "tolerance", "absolute": "absolute"}),
    "between": (Between, {}),
    "at_least": (AtLeast, {"at_least": "low"}),
    "at_most": (AtMost, {"at_most": "high"}),
    "trend": (Trend, {"trend": "direction", "along": "along"}),
    "less_than_reference": (LessThanReference,
                            {"less_than_reference": "reference", "factor": "factor"}),
    "greater_than_reference": (GreaterThanReference,
                               {"greater_than_reference": "reference", "factor": "factor"}),
}


def parse_band(table: Any) -> Band:
    """One band table (``{approx = 11.0, tolerance = 0.25}``, …) → a criteria band.

    Raises ValueError with an example of every valid form.
    """
    if not isinstance(table, dict):
        raise ValueError(f"a band is a table, e.g. {_BAND_EXAMPLE}")
    kinds = [k for k in table if k in _BAND_KEYS]
    if len(kinds) != 1:
        raise ValueError(f"a band names exactly one of {', '.join(_BAND_KEYS)}; "
                         f"got {sorted(table)}; e.g. {_BAND_EXAMPLE}")
    cls, names = _BAND_KEYS[kinds[0]]
    if cls is Between:
        value = table["between"]
        if set(table) != {"between"} or not isinstance(value, list) or len(value) != 2:
            raise ValueError(f"between = [low, high], got {table!r}")
        return Between(float(value[0]), float(value[1]))
    unknown = set(table) - set(names)
    if unknown:
        raise ValueError(f"unknown band key(s) {sorted(unknown)} for {kinds[0]}")
    try:
        return cls(**{names[k]: v for k, v in table.items()})
    except TypeError as exc:
        raise ValueError(f"bad {kinds[0]} band {table!r}: {exc}") from None


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)


class RegressionRule(_Frozen):
    """How far a metric may move against a baseline run before the gate fails.

    ``tolerance`` is a fraction of |baseline|, ``absolute`` a floor in the metric's unit.
    """

    tolerance: float = Field(ge=0)
    absolute: float = Field(default=0.0, ge=0)
    direction: Literal[DIRECTIONS]


class SweepPoint(_Frozen):
    """A check that applies at one point of a sweep: ``at = {key, value}``."""

    key: str
    value: str | float

    def si_value(self) -> float:
        """The sweep value in SI base units (bare numbers as given)."""
        return parse_any_quantity(self.value)[0]


class Check(_Frozen):
    """One named check of a figure row: metric, band, reason, regression rule."""

    metric: str
    band: Any
    reason: str = Field(min_length=1)
    regression: RegressionRule
    at: SweepPoint | None = None

    @field_validator("metric")
    @classmethod
    def _metric_name(cls, value: str) -> str:
        metric_unit(value)
        return value

    @field_validator("band", mode="before")
    @classmethod
    def _band(cls, value: Any) -> Band:
        return parse_band(value)

    @field_validator("at")
    @classmethod
    def _point(cls, value: SweepPoint | None) -> SweepPoint | None:
        if value is not None:
            value.si_value()
        return value

    @property
    def unit(self) -> str:
        """Unit of the metric (from its suffix)."""
        return metric_unit(self.metric)

    def expected(self) -> dict:
        """The band as the JSON of results.json (docs/RESULTS.md)."""
        return self.band.expected()


class RequirementText(_Frozen):
    """A requirement's definition, copied verbatim from REQUIREMENTS.md (kind ``requirement``).

    The markdown table's cells (``experiment``, ``metric``, ``pass_when``, ``why``) and the
    paragraphs that apply to the row (``rules``); the ``\\|`` of markdown table cells is
    written as ``|``.
    """

    experiment: str = Field(min_length=1)
    metric: str = Field(min_length=1)
    pass_when: str = Field(min_length=1)
    why: str = Field(min_length=1)
    rules: tuple[str, ...] = ()


class Figure(_Frozen):
    """One row of figures.toml (a reference figure, or a requirement).

    ``health = true`` marks the whole-record health requirement (H1): it is checked on every
    experiment's record, not by a ``[[row.check]]``.
    """

    id: str
    figure: str = Field(min_length=1)
    page: int | None = Field(default=None, ge=1)
    page_end: int | None = Field(default=None, ge=1)
    kind: Literal["fidelity", "requirement", "context"]
    summary: str = Field(min_length=1)
    quote: tuple[str, ...]
    values: Mapping[str, str] = Field(default_factory=dict)
    note: str = ""
    check: tuple[Check, ...] = ()
    requirement: RequirementText | None = None
    health: bool = False

    @field_validator("id")
    @classmethod
    def _id(cls, value: str) -> str:
        if not _ID_RE.fullmatch(value):
            raise ValueError(f"figure id {value!r} must be a letter and a number, e.g. 'S1'")
        return value

    @field_validator("quote", mode="before")
    @classmethod
    def _quotes(cls, value: Any) -> tuple:
        quotes = (value,) if isinstance(value, str) else tuple(value)
        if not quotes or any(not isinstance(q, str) or not q.strip() for q in quotes):
            raise ValueError("quote must be a non-empty sentence or list of sentences")
        return quotes

    @field_validator("values")
    @classmethod
    def _values(cls, value: Mapping[str, str]) -> Mapping[str, str]:
        for name, text in value.items():
            parse_any_quantity(text)
        return value

    @model_validator(mode="after")
    def _checks_for_quantitative_rows(self):
        if self.kind != "context" and not self.check and not self.health:
            raise ValueError(f"a {self.kind} row needs at least one [[row.check]]")
        if self.kind == "requirement" and self.requirement is None:
            raise ValueError("a requirement row needs its [row.requirement] definition "
                             "(copied from REQUIREMENTS.md)")
        if self.health and self.kind != "requirement":
            raise ValueError("health = true is the whole-record health requirement (kind requirement)")
        if self.page_end is not None and (self.page is None or self.page_end < self.page):
            raise ValueError("page_end needs a page before it")
        return self

    def checks_for(self, metric: str) -> tuple[Check, ...]:
        """The checks of this row on ``metric``."""
        return tuple(c for c in self.check if c.metric == metric)


@dataclass(frozen=True)
class FigureTable(Mapping[str, Figure]):
    """The reference figures by id, with the file they came from."""

    rows: tuple[Figure, ...]
    source: Path

    def __getitem__(self, figure_id: str) -> Figure:
        for row in self.rows:
            if row.id == figure_id:
                return row
        raise KeyError(figure_id)

    def __iter__(self) -> Iterator[str]:
        return (row.id for row in self.rows)

    def __len__(self) -> int:
        return len(self.rows)


def _error(problem: str, path: Path, row_id: str | None, key: str | None) -> CatalogueError:
    who = f"figure {row_id!r}" if row_id else "figure (no id)"
    return CatalogueError(f"{who}: {problem}. Example of a valid entry: {_ROW_EXAMPLE}",
                          file=str(path), key=key)


def _validate_row(raw: Any, index: int, path: Path) -> Figure:
    row_id = raw.get("id") if isinstance(raw, dict) else None
    try:
        return Figure.model_validate(raw)
    except ValidationError as exc:
        error = exc.errors()[0]
        loc = ".".join(str(p) for p in error["loc"])
        message = error["msg"].removeprefix("Value error, ")
        if error["type"] == "extra_forbidden":
            message = f"unknown key {str(error['loc'][-1])!r}"
        raise _error(message, path, row_id, f"row[{index}].{loc}" if loc else f"row[{index}]")


def _check_references(rows: tuple[Figure, ...], path: Path) -> None:
    """Ids are unique; a reference band names a row of the file and a valid metric name."""
    ids = [row.id for row in rows]
    for index, row in enumerate(rows):
        if ids.count(row.id) > 1:
            raise _error("duplicate figure id", path, row.id, f"row[{index}].id")
        for n, check in enumerate(row.check):
            band = check.band
            if isinstance(band, (LessThanReference, GreaterThanReference)):
                key = f"row[{index}].check[{n}].band"
                if band.figure not in ids:
                    raise _error(f"reference {band.reference!r} names no row of the file",
                                 path, row.id, key)
                try:
                    metric_unit(band.metric)
                except ValueError as exc:
                    raise _error(str(exc), path, row.id, key) from None


def load_figures(path: str | Path | None = None) -> FigureTable:
    """Load and validate the reference figures (default: the repository's figures.toml).

    Raises
    ------
    CatalogueError
        TOML syntax error, unknown key, missing key, bad band, duplicate id, dangling
        reference; the message names the file, the row id and the key.
    """
    path = Path(FIGURES_FILE if path is None else path)
    text = read_toml_text(path, what="reference figures", error=CatalogueError)
    table = _LOADED.get((str(path), text))
    if table is None:
        table = _figure_table(path, text)
        _LOADED.clear()  # the one table of a process, kept while its file stays the same
        _LOADED[(str(path), text)] = table
    return table


#: the last table loaded, by (its path, its file's text)
_LOADED: dict[tuple[str, str], FigureTable] = {}


def _figure_table(path: Path, text: str) -> FigureTable:
    try:
        data = loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CatalogueError(f"TOML syntax error: {exc}", file=str(path)) from None
    unknown = set(data) - {"schema", "row"}
    if unknown:
        raise _error(f"unknown key {sorted(unknown)[0]!r}", path, None, sorted(unknown)[0])
    if data.get("schema") != 1:
        raise _error("schema must be 1", path, None, "schema")
    raw_rows = data.get("row", [])
    if not raw_rows:
        raise _error("no [[row]] entries", path, None, "row")
    rows = tuple(_validate_row(raw, n, path) for n, raw in enumerate(raw_rows))
    _check_references(rows, path)
    return FigureTable(rows, path)
