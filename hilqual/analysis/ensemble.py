"""Linear models over a short window of a run: what one instant cannot say alone.

A turning gear motor makes the twin periodic in shaft angle (displacement ripple and the
leaky tooth-mesh window, once per 1/10 revolution: 140 Hz at 2.1 GPM), and at zero flow
the shaft sticks and slips; the sensor noise moves the operating point too.  One
linearisation is a snapshot at one shaft position.  A window of ``samples`` amplifier ticks
spread over ``window_s`` before the operating time gives:

- the motor-hose mode of each port at each instant, summarised by its median, range and
  the share of instants without one (a stuck shaft, :mod:`hilqual.analysis.linearize`);
- frequency responses averaged over the instants, as a chirp's H1 estimate averages the
  time-varying response over its record: the −90° bandwidth comes from this average;
- each instant's loop margins (exact for its model), summarised by their medians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hilqual.analysis.linearize import LinearModel, OperatingPoint, model_at, operating_points
from hilqual.analysis.margins import LoopMargins, active_loops, frequency_grid_hz, input_channel, margins_of
from hilqual.analysis.modes import Mode, modes, motor_hose_mode
from hilqual.metrics.frequency import FrequencyResponse, bandwidth_phase

__all__ = ["Window", "sample_times", "window_models", "MotorHoseSummary", "motor_hose_summary",
           "averaged_bandwidth_90deg_hz", "window_margins", "WINDOW_S", "SAMPLES"]

#: default window before the operating time [s] and number of instants in it
WINDOW_S, SAMPLES = 0.1, 8


@dataclass(frozen=True, eq=False)
class Window:
    """Operating points and closed-loop models at the instants of a window (last = the operating time)."""

    points: list[OperatingPoint]
    models: list[LinearModel]

    @property
    def at_s(self) -> float:
        return self.points[-1].at_s


def sample_times(at: float, window_s: float, samples: int) -> np.ndarray:
    """``samples`` times evenly over ``[at − window_s, at]`` [s] (just ``at`` for one sample)."""
    if samples <= 1 or window_s <= 0:
        return np.array([at])
    return np.linspace(at - window_s, at, samples)


def window_models(rig, scenario, at: float, *, window_s: float = WINDOW_S, samples: int = SAMPLES,
                  tables=None, seed: int = 0, noise: bool = True) -> Window:
    """Closed-loop models at ``samples`` ticks of one run, ending at the tick at or before ``at``."""
    points = operating_points(rig, scenario, sample_times(at, window_s, samples), tables=tables, seed=seed,
                              noise=noise)
    return Window(points, [model_at(p) for p in points])


@dataclass(frozen=True)
class MotorHoseSummary:
    """A port's motor-hose mode over a window (frequencies [Hz], damping ratios [1]).

    ``at`` is the mode at the operating time itself (None when absent there); the medians
    and ranges are over the instants that have one; ``absent_share`` is the share that do not.
    """

    port: str
    at: Mode | None
    median_frequency_hz: float
    median_damping_ratio: float
    frequency_range_hz: tuple[float, float]
    damping_range: tuple[float, float]
    absent_share: float

    def as_dict(self) -> dict:
        def finite(v):
            return float(v) if math.isfinite(v) else None

        return {"port": self.port, "at_operating_time": None if self.at is None else self.at.as_dict(),
                "median_frequency_hz": finite(self.median_frequency_hz),
                "median_damping_ratio": finite(self.median_damping_ratio),
                "frequency_range_hz": [finite(v) for v in self.frequency_range_hz],
                "damping_range": [finite(v) for v in self.damping_range], "absent_share": self.absent_share}


def motor_hose_summary(models: list[LinearModel], port: str) -> MotorHoseSummary:
    """The port's motor-hose mode at each instant, summarised (see :class:`MotorHoseSummary`)."""
    found = [motor_hose_mode(modes(m)[0], port) for m in models]
    present = [m for m in found if m is not None]
    f = np.array([m.frequency_hz for m in present])
    z = np.array([m.damping_ratio for m in present])
    nan2 = (math.nan, math.nan)
    return MotorHoseSummary(
        port, found[-1], float(np.median(f)) if f.size else math.nan, float(np.median(z)) if z.size else math.nan,
        (float(f.min()), float(f.max())) if f.size else nan2, (float(z.min()), float(z.max())) if z.size else nan2,
        1.0 - len(present) / len(found))


def _fr(f: np.ndarray, response: np.ndarray, step_s: float) -> FrequencyResponse:
    return FrequencyResponse(frequency_hz=f, response=response, coherence=np.ones(f.size),
                             valid=np.ones(f.size, dtype=bool), sample_rate_hz=1.0 / step_s, segment_s=math.nan)


def averaged_bandwidth_90deg_hz(models: list[LinearModel], input_column: str, output_column: str) -> float:
    """−90° bandwidth [Hz] of the response from a reference column to an output column,
    averaged over the window's models (:func:`hilqual.metrics.frequency.bandwidth_phase`)."""
    f = frequency_grid_hz(models[0])
    channel = input_channel(input_column)
    response = np.mean([m.frequency_response(channel, output_column, f) for m in models], axis=0)
    return bandwidth_phase(_fr(f, response, models[0].step_s))


def window_margins(points: list[OperatingPoint]) -> dict[str, LoopMargins]:
    """Margins of each loop in use: the median over the window's instants of each figure.

    Each instant's margins are exact for its model (:func:`hilqual.analysis.margins.margins_of`);
    the open-loop poles outside the unit circle of any instant are listed.
    """
    result = {}
    for name, key in active_loops(points[-1]).items():
        each = [margins_of(model_at(p, (key,)), key, name) for p in points]
        result[name] = LoopMargins(
            name, *(_median([getattr(m, f) for m in each]) for f in _MEDIAN_FIELDS),
            stable_gain=(_median([m.stable_gain[0] for m in each]), _median([m.stable_gain[1] for m in each])),
            unstable_open_loop=tuple(sorted({n for m in each for n in m.unstable_open_loop})),
            exact=all(m.exact for m in each))
    return result


_MEDIAN_FIELDS = ("gain_margin", "phase_margin_deg", "delay_margin_s", "crossover_hz", "phase_crossover_hz",
                  "stability_margin")


def _median(values) -> float:
    """Median of the finite values (nan when none is)."""
    finite = [v for v in values if math.isfinite(v)]
    return float(np.median(finite)) if finite else math.nan
