"""What every signal kind of the catalogue shares: the spec's base class and the parse of its
values into SI floats.

:class:`SignalSpec` keeps the wording as written (for reports), checks every level against the
kind's limits and names the interface of a kind: ``levels()``, ``times()`` and
``change_times()`` [s], ``sample(t)`` on a time grid [s].  The kinds themselves are in
:mod:`hilqual.catalogue.signal_kinds`; their parsing from a TOML inline table and the errors
that name the key are in :mod:`hilqual.catalogue.signals`.
"""

from __future__ import annotations

import json
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, PrivateAttr, model_validator

from hilqual.units import quantity_problem

__all__ = [
    "CONTROLLER_RATE_HZ",
    "NYQUIST_HZ",
    "VALVE_COMMAND_RANGE_V",
    "SignalSpec",
    "as_si",
    "as_time",
    "as_nonnegative_time",
    "as_frequency",
    "as_time_level_points",
    "time_grid",
    "render_inline_table",
]

#: Controller rate of the rig [Hz] (thesis p. 57: "The simulation has a time step of 1 ms").
CONTROLLER_RATE_HZ = 1000.0
#: Highest frequency a signal may contain [Hz]: Nyquist frequency of the controller rate.
NYQUIST_HZ = CONTROLLER_RATE_HZ / 2.0
#: PVG 32 command range [V] (thesis p. 74: 6 neutral, 3 and 9 full flow).
VALVE_COMMAND_RANGE_V = (3.0, 9.0)


def as_si(value: Any, unit: str, bare_ok: bool = False) -> float:
    """One value as written in ``unit`` (or SI base units for a ``"[dimension]"``), for a
    validator; bare numbers only where ``bare_ok``."""
    if bare_ok and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    result, problem = quantity_problem(value, unit)
    if problem is not None:
        raise ValueError(problem)
    return result


class SignalSpec(BaseModel):
    """Common machinery: level unit, limits, kept wording."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    #: unit the levels are parsed into ("Pa", "rad/s", "dimensionless" for the valve command)
    level_unit: ClassVar[str] = "dimensionless"
    #: whether a bare number is a valid level (the valve command "6.0")
    bare_levels: ClassVar[bool] = True
    #: (low, high) bounds of every level, or None
    level_limits: ClassVar[tuple[float, float] | None] = None

    _wording: str = PrivateAttr(default="")

    @property
    def wording(self) -> str:
        """The entry as written in the catalogue (for reports)."""
        return self._wording

    @classmethod
    def _level(cls, value: Any) -> float:
        return as_si(value, cls.level_unit, cls.bare_levels)

    @model_validator(mode="wrap")
    @classmethod
    def _keep_wording(cls, data: Any, handler):
        spec = handler(data)
        spec._wording = render_inline_table(data) if isinstance(data, dict) else str(data)
        return spec

    @model_validator(mode="after")
    def _check_limits(self):
        if self.level_limits is not None:
            low, high = self.level_limits
            bad = [v for v in self.levels() if not low <= v <= high]
            if bad:
                raise ValueError(f"level {bad[0]:g} outside the allowed range {low:g}…{high:g}")
        return self

    def levels(self) -> tuple[float, ...]:
        """Every level the signal can take (for range checks)."""
        raise NotImplementedError

    def times(self) -> tuple[float, ...]:
        """Every time the spec names [s] (for checks against the experiment duration)."""
        return ()

    def change_times(self) -> tuple[float, ...]:
        """When the command changes [s]: a jump, or the start or end of a ramp or oscillation
        (whole-record health counts settling and decay from these)."""
        return self.times()

    def sample(self, t) -> np.ndarray:
        """Evaluate on the time grid ``t`` [s]; returns an array in SI (the level unit)."""
        raise NotImplementedError


def as_time(value: Any) -> float:
    """A time as written (``"2 s"``, ``"500 ms"``) in s, for a validator."""
    return as_si(value, "[time]")


def as_nonnegative_time(value: Any) -> float:
    """A time in s that is not before 0 s (times count from the start of the run)."""
    seconds = as_time(value)
    if seconds < 0:
        raise ValueError(f"negative time {value!r}; times count from 0 s")
    return seconds


def as_frequency(value: Any) -> float:
    """A frequency in Hz in (0, :data:`NYQUIST_HZ`]: a signal the 1 kHz controller can
    sample."""
    hertz = as_si(value, "Hz")
    if not 0 < hertz <= NYQUIST_HZ:
        raise ValueError(
            f"frequency {value!r} must lie in (0, {NYQUIST_HZ:g}] Hz: the Nyquist frequency "
            f"of the {CONTROLLER_RATE_HZ:g} Hz controller"
        )
    return hertz


def as_time_level_points(cls, points: Any) -> tuple[tuple[float, float], ...]:
    """``[[time, level], ...]`` as (time [s], level [the unit of ``cls``]) pairs, the times
    from 0 s and strictly increasing (a validator of ``cls``: a step's or a sequence's)."""
    if not isinstance(points, (list, tuple)) or not points:
        raise ValueError("expected a non-empty list of [time, level] pairs")
    parsed = []
    for point in points:
        if not isinstance(point, (list, tuple)) or len(point) != 2:
            raise ValueError(f"each point must be [time, level], got {point!r}")
        parsed.append((as_nonnegative_time(point[0]), cls._level(point[1])))
    times = [p[0] for p in parsed]
    if any(b <= a for a, b in zip(times, times[1:])):
        raise ValueError(f"point times must increase strictly, got {times}")
    return tuple(parsed)


def time_grid(t) -> np.ndarray:
    """The time grid ``t`` [s] as a float array."""
    return np.asarray(t, dtype=float)


def render_inline_table(data: Any) -> str:
    """Render a parsed TOML value back as inline TOML (the wording kept for reports)."""
    if isinstance(data, dict):
        items = ", ".join(f"{k} = {render_inline_table(v)}" for k, v in data.items())
        return "{" + items + "}"
    if isinstance(data, (list, tuple)):
        return "[" + ", ".join(render_inline_table(v) for v in data) + "]"
    if isinstance(data, bool):
        return "true" if data else "false"
    if isinstance(data, str):
        return json.dumps(data, ensure_ascii=False)
    return repr(data)
