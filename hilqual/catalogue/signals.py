"""Signal generators of the catalogue: declarative specs parsed once into SI floats.

A catalogue entry writes a signal as a TOML inline table with unit strings, e.g.::

    reference = {kind = "chirp", offset = "0.1 normalized", amplitude = "0.03 normalized",
                 f0 = "0.5 Hz", f1 = "30 Hz", start = "1 s", stop = "11 s"}

:func:`parse_signal` validates it (unknown key, missing unit, wrong dimension, negative
duration, frequency above the Nyquist frequency of the 1 kHz controller are errors) into a
frozen spec whose fields are SI floats; ``spec.wording`` keeps the original text for reports
(PyBaMM ``experiment/step`` style).  ``spec.sample(t)`` evaluates it on a time grid.

Kinds (``kind = ...``) and their keys; *level* keys take the unit of the signal
(pressure, speed, or the bare 3…9 V valve command):

========== ===================================================================================
hold       ``value``
step       ``initial`` and either ``final`` + ``at`` (time) or ``steps = [[time, level], ...]``
staircase  ``levels = [level, ...]``, ``dwell`` (time per level), ``start`` (default 0 s)
ramp       ``initial``, ``final``, ``start``, ``stop``; constant outside [start, stop]
sine       ``offset``, ``amplitude``, ``frequency``, ``start`` (0 s), ``stop`` (none),
           ``phase`` (``"0 deg"``); ``offset`` outside [start, stop]
chirp      ``offset``, ``amplitude``, ``f0``, ``f1``, ``start``, ``stop``,
           ``sweep = "linear" | "logarithmic"``; ``offset`` outside [start, stop]
sequence   ``points = [[time, level], ...]``, ``interpolation = "previous" | "linear"``
========== ===================================================================================

The module is longer than 450 lines because it is one concept -- the seven signal kinds
of the catalogue, their shared unit and range validation, and the error messages that
name the key -- and a kind is read most easily next to the others.
"""

from __future__ import annotations

import re

import functools
import json
import math
from typing import Annotated, Any, ClassVar, Literal, Union

import numpy as np
import scipy.signal
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    Discriminator,
    Tag,
    TypeAdapter,
    ValidationError,
    field_validator,
    model_validator,
)

from hilqual.errors import CatalogueError
from hilqual.units import quantity_problem

__all__ = [
    "CONTROLLER_RATE_HZ",
    "NYQUIST_HZ",
    "VALVE_COMMAND_RANGE_V",
    "SIGNAL_EXAMPLES",
    "Hold",
    "Step",
    "Staircase",
    "Ramp",
    "Sine",
    "Chirp",
    "Sequence",
    "signal_type",
    "tag_of",
    "dotted_key",
    "parse_signal",
    "render_inline_table",
    "catalogue_error_from_validation",
]

#: Controller rate of the rig [Hz] (thesis p. 57: "The simulation has a time step of 1 ms").
CONTROLLER_RATE_HZ = 1000.0
#: Highest frequency a signal may contain [Hz]: Nyquist frequency of the controller rate.
NYQUIST_HZ = CONTROLLER_RATE_HZ / 2.0
#: PVG 32 command range [V] (thesis p. 74: 6 neutral, 3 and 9 full flow).
VALVE_COMMAND_RANGE_V = (3.0, 9.0)

#: One valid entry per kind, shown in parse errors.
SIGNAL_EXAMPLES = {
    "hold": '{kind = "hold", value = "300 psi"}',
    "step": '{kind = "step", initial = "500 psi", final = "300 psi", at = "1 s"}',
    "staircase": '{kind = "staircase", levels = ["200 psi", "500 psi"], dwell = "2 s"}',
    "ramp": '{kind = "ramp", initial = "0 normalized", final = "0.1 normalized", '
    'start = "1 s", stop = "2 s"}',
    "sine": '{kind = "sine", offset = "300 psi", amplitude = "50 psi", frequency = "2 Hz"}',
    "chirp": '{kind = "chirp", offset = "0.1 normalized", amplitude = "0.03 normalized", '
    'f0 = "0.5 Hz", f1 = "30 Hz", start = "1 s", stop = "11 s"}',
    "sequence": '{kind = "sequence", points = [["0 s", 6.0], ["2 s", 5.25]]}',
}


def _quantity(value: Any, unit: str, bare_ok: bool = False) -> float:
    """Parse one value for a validator; bare numbers only where ``bare_ok``."""
    if bare_ok and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    result, problem = quantity_problem(value, unit)
    if problem is not None:
        raise ValueError(problem)
    return result


class _Signal(BaseModel):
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
        return _quantity(value, cls.level_unit, cls.bare_levels)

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


def _time(value: Any) -> float:
    return _quantity(value, "[time]")


def _nonnegative_time(value: Any) -> float:
    seconds = _time(value)
    if seconds < 0:
        raise ValueError(f"negative time {value!r}; times count from 0 s")
    return seconds


def _frequency(value: Any) -> float:
    hertz = _quantity(value, "Hz")
    if not 0 < hertz <= NYQUIST_HZ:
        raise ValueError(
            f"frequency {value!r} must lie in (0, {NYQUIST_HZ:g}] Hz: the Nyquist frequency "
            f"of the {CONTROLLER_RATE_HZ:g} Hz controller"
        )
    return hertz


def _time_level_points(cls, points: Any) -> tuple[tuple[float, float], ...]:
    if not isinstance(points, (list, tuple)) or not points:
        raise ValueError("expected a non-empty list of [time, level] pairs")
    parsed = []
    for point in points:
        if not isinstance(point, (list, tuple)) or len(point) != 2:
            raise ValueError(f"each point must be [time, level], got {point!r}")
        parsed.append((_nonnegative_time(point[0]), cls._level(point[1])))
    times = [p[0] for p in parsed]
    if any(b <= a for a, b in zip(times, times[1:])):
        raise ValueError(f"point times must increase strictly, got {times}")
    return tuple(parsed)


def _grid(t) -> np.ndarray:
    return np.asarray(t, dtype=float)


class Hold(_Signal):
    """A constant level."""

    kind: Literal["hold"]
    value: float

    _value = field_validator("value", mode="before")(classmethod(lambda cls, v: cls._level(v)))

    def levels(self):
        return (self.value,)

    def sample(self, t):
        return np.full_like(_grid(t), self.value)


class Step(_Signal):
    """One step (``initial`` → ``final`` at ``at``) or several (``steps``)."""

    kind: Literal["step"]
    initial: float
    final: float | None = None
    at: float | None = None
    steps: tuple[tuple[float, float], ...] = ()

    _initial = field_validator("initial", "final", mode="before")(
        classmethod(lambda cls, v: cls._level(v))
    )
    _at = field_validator("at", mode="before")(classmethod(lambda cls, v: _nonnegative_time(v)))
    _steps = field_validator("steps", mode="before")(classmethod(_time_level_points))

    @model_validator(mode="after")
    def _one_form(self):
        single = self.final is not None or self.at is not None
        if single == bool(self.steps) or (single and (self.final is None or self.at is None)):
            raise ValueError("give either 'final' and 'at', or 'steps' = [[time, level], ...]")
        return self

    def _points(self) -> tuple[tuple[float, float], ...]:
        return self.steps or ((self.at, self.final),)

    def levels(self):
        return (self.initial, *(level for _, level in self._points()))

    def times(self):
        return tuple(time for time, _ in self._points())

    def sample(self, t):
        t = _grid(t)
        out = np.full_like(t, self.initial)
        for time, level in self._points():
            out[t >= time] = level
        return out


class Staircase(_Signal):
    """``levels`` held for ``dwell`` each from ``start``; the first before, the last after."""

    kind: Literal["staircase"]
    levels_: tuple[float, ...] = Field(alias="levels")
    dwell: float
    start: float = 0.0

    @field_validator("levels_", mode="before")
    @classmethod
    def _levels(cls, value):
        if not isinstance(value, (list, tuple)) or not value:
            raise ValueError("expected a non-empty list of levels")
        return tuple(cls._level(v) for v in value)

    @field_validator("dwell", mode="before")
    @classmethod
    def _dwell(cls, value):
        seconds = _time(value)
        if seconds <= 0:
            raise ValueError(f"dwell {value!r} must be positive")
        return seconds

    _start = field_validator("start", mode="before")(
        classmethod(lambda cls, v: _nonnegative_time(v))
    )

    def levels(self):
        return self.levels_

    def times(self):
        return (self.start + self.dwell * len(self.levels_),)

    def change_times(self):
        return tuple(self.start + self.dwell * k for k in range(1, len(self.levels_))
                     if self.levels_[k] != self.levels_[k - 1])

    def sample(self, t):
        index = np.floor((_grid(t) - self.start) / self.dwell)
        index = np.clip(index, 0, len(self.levels_) - 1).astype(int)
        return np.asarray(self.levels_, dtype=float)[index]


class Ramp(_Signal):
    """Linear from ``initial`` at ``start`` to ``final`` at ``stop``."""

    kind: Literal["ramp"]
    initial: float
    final: float
    start: float
    stop: float

    _levels = field_validator("initial", "final", mode="before")(
        classmethod(lambda cls, v: cls._level(v))
    )
    _times = field_validator("start", "stop", mode="before")(
        classmethod(lambda cls, v: _nonnegative_time(v))
    )

    @model_validator(mode="after")
    def _ordered(self):
        if self.stop <= self.start:
            raise ValueError(f"stop ({self.stop:g} s) must come after start ({self.start:g} s)")
        return self

    def levels(self):
        return (self.initial, self.final)

    def times(self):
        return (self.start, self.stop)

    def sample(self, t):
        return np.interp(_grid(t), [self.start, self.stop], [self.initial, self.final])


class _Oscillation(_Signal):
    """Shared keys of sine and chirp: offset, amplitude and the active window."""

    offset: float
    amplitude: float
    start: float = 0.0
    stop: float | None = None

    _offset = field_validator("offset", mode="before")(classmethod(lambda cls, v: cls._level(v)))
    _times = field_validator("start", "stop", mode="before")(
        classmethod(lambda cls, v: _nonnegative_time(v))
    )

    @field_validator("amplitude", mode="before")
    @classmethod
    def _amplitude(cls, value):
        amplitude = cls._level(value)
        if amplitude < 0:
            raise ValueError(f"amplitude {value!r} must not be negative")
        return amplitude

    @model_validator(mode="after")
    def _window(self):
        if self.stop is not None and self.stop <= self.start:
            raise ValueError(f"stop ({self.stop:g} s) must come after start ({self.start:g} s)")
        return self

    def levels(self):
        return (self.offset - self.amplitude, self.offset + self.amplitude)

    def times(self):
        return (self.start,) if self.stop is None else (self.start, self.stop)

    def _active(self, t: np.ndarray) -> np.ndarray:
        stop = math.inf if self.stop is None else self.stop
        return (t >= self.start) & (t <= stop)


class Sine(_Oscillation):
    """``offset + amplitude·sin(2π·frequency·(t − start) + phase)`` inside [start, stop]."""

    kind: Literal["sine"]
    frequency: float
    phase: float = 0.0

    _frequency = field_validator("frequency", mode="before")(
        classmethod(lambda cls, v: _frequency(v))
    )
    _phase = field_validator("phase", mode="before")(
        classmethod(lambda cls, v: _quantity(v, "rad"))
    )

    def sample(self, t):
        t = _grid(t)
        wave = np.sin(2.0 * np.pi * self.frequency * (t - self.start) + self.phase)
        return np.where(self._active(t), self.offset + self.amplitude * wave, self.offset)


class Chirp(_Oscillation):
    """Swept sine from ``f0`` at ``start`` to ``f1`` at ``stop`` (scipy.signal.chirp).

    The sweep starts at phase 0 (a sine), so the signal is continuous at ``start``.
    :meth:`instantaneous_frequency` maps time to frequency for effort-at-frequency metrics.
    """

    kind: Literal["chirp"]
    stop: float
    f0: float
    f1: float
    sweep: Literal["linear", "logarithmic"] = "linear"

    _frequencies = field_validator("f0", "f1", mode="before")(
        classmethod(lambda cls, v: _frequency(v))
    )

    def _scipy_method(self) -> str:
        return "linear" if self.sweep == "linear" else "logarithmic"

    def sample(self, t):
        t = _grid(t)
        tau = np.clip(t - self.start, 0.0, self.stop - self.start)
        wave = scipy.signal.chirp(tau, self.f0, self.stop - self.start, self.f1,
                                  method=self._scipy_method(), phi=-90.0)
        return np.where(self._active(t), self.offset + self.amplitude * wave, self.offset)

    def instantaneous_frequency(self, t) -> np.ndarray:
        """Instantaneous frequency [Hz] at times ``t`` [s]; NaN outside [start, stop].

        linear: f0 + (f1 − f0)·τ/T; logarithmic: f0·(f1/f0)^(τ/T); τ = t − start,
        T = stop − start (the definitions of scipy.signal.chirp).
        """
        t = _grid(t)
        fraction = (t - self.start) / (self.stop - self.start)
        if self.sweep == "linear":
            frequency = self.f0 + (self.f1 - self.f0) * fraction
        else:
            frequency = self.f0 * (self.f1 / self.f0) ** fraction
        return np.where(self._active(t), frequency, np.nan)


class Sequence(_Signal):
    """(time, level) points: held until the next point, or interpolated linearly."""

    kind: Literal["sequence"]
    points: tuple[tuple[float, float], ...]
    interpolation: Literal["previous", "linear"] = "previous"

    _points = field_validator("points", mode="before")(classmethod(_time_level_points))

    def levels(self):
        return tuple(level for _, level in self.points)

    def times(self):
        return tuple(time for time, _ in self.points)

    def change_times(self):
        if self.interpolation == "linear":
            return self.times()
        return tuple(time for k, (time, level) in enumerate(self.points)
                     if k > 0 and level != self.points[k - 1][1])

    def sample(self, t):
        t = _grid(t)
        times = np.array(self.times())
        values = np.array(self.levels())
        if self.interpolation == "linear":
            return np.interp(t, times, values)
        index = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
        return values[index]


_KINDS = (Hold, Step, Staircase, Ramp, Sine, Chirp, Sequence)
_KIND_NAMES = ", ".join(SIGNAL_EXAMPLES)


def tag_of(field: str):
    """A discriminator reading ``field`` and tagging the member ``"field=value"``.

    The tag appears in pydantic error locations; :func:`dotted_key` drops such parts.
    """
    def discriminate(value: Any) -> str | None:
        found = value.get(field) if isinstance(value, dict) else getattr(value, field, None)
        return None if found is None else f"{field}={found}"

    return discriminate


@functools.lru_cache(maxsize=None)
def signal_type(unit: str, bare_levels: bool = False,
                limits: tuple[float, float] | None = None):
    """The discriminated union of signal specs whose levels are in ``unit``.

    Parameters
    ----------
    unit : str
        Unit the levels are converted to (``"Pa"``, ``"rad/s"``, ``"V"``).
    bare_levels : bool
        Accept bare numbers as levels in ``unit`` (the valve command ``6.0`` [V]).
    limits : (float, float), optional
        Allowed range of every level (``VALVE_COMMAND_RANGE_V`` for the valve).
    """
    suffix = f"[{unit}]"
    members = tuple(
        Annotated[type(cls.__name__ + suffix, (cls,), {
            "__module__": __name__, "__qualname__": cls.__qualname__ + suffix,
            "level_unit": unit, "bare_levels": bare_levels, "level_limits": limits,
        }), Tag(f"kind={cls.model_fields['kind'].annotation.__args__[0]}")]
        for cls in _KINDS
    )
    return Annotated[Union[members], Discriminator(
        tag_of("kind"), custom_error_type="signal_kind",
        custom_error_message=f"a signal needs kind = one of {_KIND_NAMES}",
    )]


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


def _example_for(data: Any) -> str:
    kind = data.get("kind") if isinstance(data, dict) else None
    if kind in SIGNAL_EXAMPLES:
        return SIGNAL_EXAMPLES[kind]
    return "one of " + "; ".join(SIGNAL_EXAMPLES.values())


def dotted_key(loc: tuple, prefix: str = "") -> str:
    """pydantic error location → ``"metrics[0].name"``, without discriminator tags."""
    key = prefix
    for item in loc:
        if isinstance(item, int):
            key += f"[{item}]"
        elif "=" not in str(item):
            key += ("." if key else "") + str(item)
    return key


def catalogue_error_from_validation(exc: ValidationError, *, file, experiment: str | None,
                                    prefix: str = "", example: str = "") -> CatalogueError:
    """Turn the first pydantic error into a CatalogueError naming file, experiment and key."""
    error = exc.errors()[0]
    key = dotted_key(error["loc"], prefix) or None
    last = key.rsplit(".", 1)[-1] if key else ""
    message = error["msg"].removeprefix("Value error, ")
    nested = re.match(r"(options(?:\.\w+)?): (.*)", message, re.S)
    if nested and key:  # a metric's typed options name the option they refuse
        key, message = f"{key}.{nested.group(1)}", nested.group(2)
    if error["type"] == "extra_forbidden":
        message = f"unknown key {last!r}"
    elif error["type"] == "missing":
        message = f"missing required key {last!r}"
    who = f"experiment {experiment!r}" if experiment else "experiment (no id)"
    text = f"{who}: {message}"
    if example:
        text += f". Example of a valid entry: {example}"
    return CatalogueError(text, file=file, key=key)


def parse_signal(table: Any, *, unit: str, bare_levels: bool = False,
                 limits: tuple[float, float] | None = None, file=None,
                 experiment: str | None = None, key: str = ""):
    """Validate one signal inline table into a frozen spec with SI fields.

    Raises
    ------
    CatalogueError
        Naming ``file``, ``experiment`` and the dotted ``key`` of the bad entry, with an
        example of a valid entry of that kind.
    """
    adapter = TypeAdapter(signal_type(unit, bare_levels, limits))
    try:
        return adapter.validate_python(table)
    except ValidationError as exc:
        raise catalogue_error_from_validation(
            exc, file=file, experiment=experiment, prefix=key, example=_example_for(table)
        ) from None
