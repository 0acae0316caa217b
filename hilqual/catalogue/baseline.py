"""An experiment's ``[trace_baseline]``: which signals of its trace are compared with the
approved run's, and the tube's tolerances (:mod:`hilqual.baselines`).

Every key is optional; an absent one takes the default of :mod:`hilqual.baselines.tolerances`
(the one place the defaults are)::

    [trace_baseline]
    signals = ["pressure_b_pa", "speed_meas_b_rad_s"]   # [] compares nothing
    time_tolerance = "10 ms"                            # the tube's half-width
    relative_tolerance = 0.01                           # its half-height: this share of the
                                                        # approved trace's range, ...
    value_tolerance = { pressure_b_pa = "15 psi" }      # ... or at least this (per signal)
"""

from __future__ import annotations

import re
from typing import Any, Mapping

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from hilqual.columns import column_unit
from hilqual.units import quantity_problem

__all__ = ["TraceBaseline", "EXAMPLE"]

_COLUMN_RE = re.compile(r"[a-z][a-z0-9_]*")
EXAMPLE = ('[trace_baseline] signals = ["pressure_b_pa"], time_tolerance = "10 ms", '
           'relative_tolerance = 0.01, value_tolerance = { pressure_b_pa = "15 psi" }')


def _column(name: Any) -> str:
    if not isinstance(name, str) or not _COLUMN_RE.fullmatch(name):
        raise ValueError(f"trace column {name!r} must be snake_case (docs/CONTRACTS.md)")
    return name


class TraceBaseline(BaseModel):
    """``[trace_baseline]`` as written, SI inside (None: the default)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    signals: tuple[str, ...] | None = None
    time_tolerance: float | None = Field(default=None, description="[s]")
    relative_tolerance: float | None = Field(default=None, ge=0.0, le=1.0,
                                             description="[1] of the approved trace's range")
    value_tolerance: Mapping[str, float] = Field(default_factory=dict,
                                                 description="signal -> floor [SI]")

    @field_validator("signals", mode="before")
    @classmethod
    def _signals(cls, value):
        if value is None:
            return None
        if not isinstance(value, (list, tuple)):
            raise ValueError('signals = ["pressure_a_pa", ...], a list of trace columns')
        names = [_column(v) for v in value]
        if len(set(names)) != len(names):
            raise ValueError(f"signals {names} names a column twice")
        return tuple(names)

    @field_validator("time_tolerance", mode="before")
    @classmethod
    def _time(cls, value):
        if value is None:
            return None
        seconds, problem = quantity_problem(value, "s")
        if problem is not None:
            raise ValueError(problem)
        if not 0 <= seconds <= 10.0:
            raise ValueError(f"time_tolerance {value!r} must be between 0 and 10 s")
        return seconds

    @field_validator("value_tolerance", mode="before")
    @classmethod
    def _values(cls, value):
        if not isinstance(value, dict):
            raise ValueError('value_tolerance = { pressure_a_pa = "15 psi" }: signal -> quantity')
        out = {}
        for name, text in value.items():
            try:
                unit = column_unit(_column(name))
            except ValueError as exc:
                raise ValueError(f"value_tolerance.{name}: {exc}") from None
            si, problem = quantity_problem(text, unit)
            if problem is not None:
                raise ValueError(f"value_tolerance.{name}: {problem}")
            if si < 0:
                raise ValueError(f"value_tolerance.{name} {text!r} must not be negative")
            out[name] = si
        return out

    @model_validator(mode="after")
    def _tolerances_of_compared_signals(self):
        if self.signals is not None:
            extra = sorted(set(self.value_tolerance) - set(self.signals))
            if extra:
                raise ValueError(f"value_tolerance names {extra}, which signals "
                                 f"{list(self.signals)} does not compare")
        return self
