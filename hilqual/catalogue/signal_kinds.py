"""The seven signal kinds of the catalogue: hold, step, staircase, ramp, sine, chirp, sequence.

Each kind is a frozen spec whose fields are SI floats: levels in the unit of the signal (Pa,
rad/s, or the valve command's V), times [s], frequencies [Hz] and phases [rad].  It gives its
levels (for the range checks), the times it names and those at which it changes [s], and its
values on a time grid (``sample(t)``).  The keys of each kind are listed in
:mod:`hilqual.catalogue.signals`, which parses a TOML inline table into one of them.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from hilqual.catalogue.signal_base import (
    SignalSpec,
    as_frequency,
    as_nonnegative_time,
    as_si,
    as_time,
    as_time_level_points,
    time_grid,
)

__all__ = ["Hold", "Step", "Staircase", "Ramp", "Sine", "Chirp", "Sequence", "KINDS"]


class Hold(SignalSpec):
    """A constant level."""

    kind: Literal["hold"]
    value: float

    _value = field_validator("value", mode="before")(classmethod(lambda cls, v: cls._level(v)))

    def levels(self):
        return (self.value,)

    def sample(self, t):
        return np.full_like(time_grid(t), self.value)


class Step(SignalSpec):
    """One step (``initial`` → ``final`` at ``at``) or several (``steps``)."""

    kind: Literal["step"]
    initial: float
    final: float | None = None
    at: float | None = None
    steps: tuple[tuple[float, float], ...] = ()

    _initial = field_validator("initial", "final", mode="before")(
        classmethod(lambda cls, v: cls._level(v))
    )
    _at = field_validator("at", mode="before")(classmethod(lambda cls, v: as_nonnegative_time(v)))
    _steps = field_validator("steps", mode="before")(classmethod(as_time_level_points))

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
        t = time_grid(t)
        out = np.full_like(t, self.initial)
        for time, level in self._points():
            out[t >= time] = level
        return out


class Staircase(SignalSpec):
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
        seconds = as_time(value)
        if seconds <= 0:
            raise ValueError(f"dwell {value!r} must be positive")
        return seconds

    _start = field_validator("start", mode="before")(
        classmethod(lambda cls, v: as_nonnegative_time(v))
    )

    def levels(self):
        return self.levels_

    def times(self):
        return (self.start + self.dwell * len(self.levels_),)

    def change_times(self):
        return tuple(self.start + self.dwell * k for k in range(1, len(self.levels_))
                     if self.levels_[k] != self.levels_[k - 1])

    def sample(self, t):
        index = np.floor((time_grid(t) - self.start) / self.dwell)
        index = np.clip(index, 0, len(self.levels_) - 1).astype(int)
        return np.asarray(self.levels_, dtype=float)[index]


class Ramp(SignalSpec):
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
        classmethod(lambda cls, v: as_nonnegative_time(v))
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
        return np.interp(time_grid(t), [self.start, self.stop], [self.initial, self.final])


class _Oscillation(SignalSpec):
    """Shared keys of sine and chirp: offset, amplitude and the active window."""

    offset: float
    amplitude: float
    start: float = 0.0
    stop: float | None = None

    _offset = field_validator("offset", mode="before")(classmethod(lambda cls, v: cls._level(v)))
    _times = field_validator("start", "stop", mode="before")(
        classmethod(lambda cls, v: as_nonnegative_time(v))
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
        classmethod(lambda cls, v: as_frequency(v))
    )
    _phase = field_validator("phase", mode="before")(
        classmethod(lambda cls, v: as_si(v, "rad"))
    )

    def sample(self, t):
        t = time_grid(t)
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
        classmethod(lambda cls, v: as_frequency(v))
    )

    def _scipy_method(self) -> str:
        return "linear" if self.sweep == "linear" else "logarithmic"

    def sample(self, t):
        t = time_grid(t)
        tau = np.clip(t - self.start, 0.0, self.stop - self.start)
        import scipy.signal  # only a chirp needs it (a second to import)

        wave = scipy.signal.chirp(tau, self.f0, self.stop - self.start, self.f1,
                                  method=self._scipy_method(), phi=-90.0)
        return np.where(self._active(t), self.offset + self.amplitude * wave, self.offset)

    def instantaneous_frequency(self, t) -> np.ndarray:
        """Instantaneous frequency [Hz] at times ``t`` [s]; NaN outside [start, stop].

        linear: f0 + (f1 − f0)·τ/T; logarithmic: f0·(f1/f0)^(τ/T); τ = t − start,
        T = stop − start (the definitions of scipy.signal.chirp).
        """
        t = time_grid(t)
        fraction = (t - self.start) / (self.stop - self.start)
        if self.sweep == "linear":
            frequency = self.f0 + (self.f1 - self.f0) * fraction
        else:
            frequency = self.f0 * (self.f1 / self.f0) ** fraction
        return np.where(self._active(t), frequency, np.nan)


class Sequence(SignalSpec):
    """(time, level) points: held until the next point, or interpolated linearly."""

    kind: Literal["sequence"]
    points: tuple[tuple[float, float], ...]
    interpolation: Literal["previous", "linear"] = "previous"

    _points = field_validator("points", mode="before")(classmethod(as_time_level_points))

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
        t = time_grid(t)
        times = np.array(self.times())
        values = np.array(self.levels())
        if self.interpolation == "linear":
            return np.interp(t, times, values)
        index = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
        return values[index]


#: every kind, in the order of the kinds table (:mod:`hilqual.catalogue.signals`)
KINDS = (Hold, Step, Staircase, Ramp, Sine, Chirp, Sequence)
