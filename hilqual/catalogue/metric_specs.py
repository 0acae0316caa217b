"""What an experiment measures and how it is judged: its ``[[metrics]]`` and ``[[criteria]]``.

A :class:`MetricSpec` names a metric (its unit is its name's suffix,
:func:`hilqual.units.metric_unit`), its kind and typed options
(:mod:`hilqual.qualify.kinds`), the trace columns it reads and its time window [s]; a
:class:`CriterionSpec` applies a thesis figure's check to one of those metrics, or is the
user's own band.  The cross-key checks (a criterion's metric exists, a column is a trace
column) are in :mod:`hilqual.catalogue.consistency`; the keys are listed in
:mod:`hilqual.catalogue.schema`.
"""

from __future__ import annotations

import math
import re
from typing import Any, Mapping

from pydantic import Field, PrivateAttr, field_validator, model_validator

from hilqual.catalogue._model import Model, si
from hilqual.qualify.figures import metric_unit, parse_band
from hilqual.qualify.kinds import METRIC_KINDS, parse_options

__all__ = ["MetricSpec", "CriterionSpec", "finite_band"]

_COLUMN_RE = re.compile(r"[a-z][a-z0-9_]*")
_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


def _window(value: Any) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ValueError('window = ["start", "stop"], e.g. ["1 s", "11 s"]')
    start, stop = (si(v, "[time]") for v in value)
    if start < 0 or stop <= start:
        raise ValueError(f"window {list(value)} must satisfy 0 ≤ start < stop")
    return (start, stop)


class MetricSpec(Model):
    """Which metric to compute on which trace columns and time window.

    ``options`` are kept as written (for the report); ``typed_options`` is their validated
    model (:mod:`hilqual.qualify.options`): an unknown or malformed option fails here.
    """

    name: str
    kind: str
    input: str | None = None
    output: str | None = None
    window: tuple[float, float] | None = None
    options: Mapping[str, Any] = Field(default_factory=dict)

    _typed: Any = PrivateAttr(default=None)

    @field_validator("kind", mode="before")
    @classmethod
    def _known_kind(cls, value):
        if value not in METRIC_KINDS:  # the registry's message: "did you mean", the kinds
            parse_options(str(value), {})
        return value

    @model_validator(mode="after")
    def _typed_options(self):
        self._typed = parse_options(self.kind, self.options)
        return self

    @property
    def typed_options(self):
        """The options as their typed model (SI values, defaults filled in)."""
        return self._typed

    def columns(self) -> tuple[str, ...]:
        """Every trace column the metric reads (input, output, columns, minus, pairs)."""
        opts = self._typed
        names = [self.input, self.output, *(getattr(opts, "columns", None) or ()),
                 getattr(opts, "minus", None),
                 *(c for pair in getattr(opts, "pairs", ()) for c in pair)]
        return tuple(dict.fromkeys(n for n in names if n))

    @field_validator("name")
    @classmethod
    def _name(cls, value: str) -> str:
        metric_unit(value)
        return value

    @field_validator("input", "output")
    @classmethod
    def _column(cls, value: str | None) -> str | None:
        if value is not None and not _COLUMN_RE.fullmatch(value):
            raise ValueError(f"trace column {value!r} must be snake_case (docs/CONTRACTS.md)")
        return value

    _window = field_validator("window", mode="before")(classmethod(lambda cls, v: _window(v)))

    @property
    def unit(self) -> str:
        return metric_unit(self.name)


def finite_band(value: Any):
    """A band table (figures.toml forms) whose numbers are all finite, parsed."""
    if isinstance(value, dict):
        numbers = [v for x in value.values() for v in (x if isinstance(x, list) else [x])]
        bad = [v for v in numbers if isinstance(v, float) and not math.isfinite(v)]
        if bad:
            raise ValueError(f"band {value!r} holds {bad[0]}: every number of a band must be "
                             "finite")
    return parse_band(value)


class CriterionSpec(Model):
    """A figure check to apply to one of the experiment's metrics, or the user's own
    criterion (``name`` and ``band``, no ``figure``)."""

    figure: str | None = None
    name: str | None = None
    metric: str
    band: Any = None
    reason: str | None = Field(default=None, min_length=1)

    @field_validator("band", mode="before")
    @classmethod
    def _band(cls, value: Any):
        return None if value is None else finite_band(value)

    @field_validator("name")
    @classmethod
    def _name(cls, value: str | None) -> str | None:
        if value is not None and not _NAME_RE.fullmatch(value):
            raise ValueError(f"name {value!r}: letters, digits, '-', '_' and '.', e.g. "
                             "'leak-at-1500-psi'")
        return value

    @model_validator(mode="after")
    def _figure_or_own(self):
        if self.figure is not None and (self.name is not None or self.reason is not None):
            raise ValueError("a criterion names a thesis figure (figure = ...) or is your own "
                             "(name = ..., band = ..., reason = ...), not both")
        if self.figure is None and (self.name is None or self.band is None):
            raise ValueError("a criterion needs figure = \"S1\" (a thesis figure's check), or "
                             "name = ... and band = ... (your own)")
        return self

    @property
    def is_user(self) -> bool:
        """The user's own criterion (no thesis figure)."""
        return self.figure is None
