"""Levels of a signal: window statistics, peaks against a baseline, plateaus of a reference.

Pure functions of raw arrays (time [s], signals in any one unit), as the other metric
modules; the catalogue's ``peak``, ``min``, ``mean``, ``slope`` and ``steady_state`` kinds
call them.  A value that cannot be computed raises :class:`MetricUndefined` with the reason
(the caller reports NaN with it).

- :func:`window_mean`, :func:`window_min`, :func:`window_max`, :func:`window_slope`;
- :func:`rise_over_baseline` (the largest value over the mean of a baseline window: a
  pressure spike, C3), :func:`deviation_peak` (the sample of largest deviation from a
  baseline), :func:`peak_lag` (between two signals' deviation peaks: F1's ≈50 ms),
  :func:`error_at_peak_pct`, :func:`cycle_growth` (least-squares slope of per-cycle maxima:
  B4's "pressures rise as higher velocities occur");
- :func:`plateaus` (runs of a constant reference, their settled part) and
  :func:`plateau_statistic` (steady-state errors, largest mean, peak-to-peak variation).
- :func:`moving_average` (centred), used where a metric reads a smoothed signal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from hilqual.metrics._validate import window_mask as mask

__all__ = ["MetricUndefined", "Plateau", "window_mean", "window_min", "window_max",
           "window_abs_max", "window_peak_to_peak", "window_slope", "rise_over_baseline", "deviation_peak",
           "peak_lag", "error_at_peak_pct", "cycle_growth", "first_change_delay", "plateaus", "plateau_statistic",
           "moving_average"]


class MetricUndefined(ValueError):
    """The metric is not defined on this record (the message says why)."""


def _selected(t, y, window) -> np.ndarray:
    sel = mask(t, window)
    if not sel.any():
        raise MetricUndefined(f"no sample in the window {list(window)}")
    return np.asarray(y)[sel]


def window_mean(t, y, window=None) -> float:
    """Mean of ``y`` over ``window`` [unit of y]."""
    return float(np.mean(_selected(t, y, window)))


def window_min(t, y, window=None) -> float:
    """Minimum of ``y`` over ``window``."""
    return float(np.min(_selected(t, y, window)))


def window_max(t, y, window=None) -> float:
    """Maximum of ``y`` over ``window``."""
    return float(np.max(_selected(t, y, window)))


def window_abs_max(t, y, window=None) -> float:
    """Largest magnitude of ``y`` over ``window``."""
    return float(np.max(np.abs(_selected(t, y, window))))


def window_peak_to_peak(t, y, window=None) -> float:
    """Peak-to-peak of ``y`` over ``window`` [unit of y]."""
    return float(np.ptp(_selected(t, y, window)))


def window_slope(t, y, window=None) -> float:
    """Least-squares slope of ``y`` over ``window`` [unit of y per s]."""
    sel = mask(t, window)
    if sel.sum() < 2:
        raise MetricUndefined("fewer than two samples in the window")
    return float(np.polyfit(t[sel], np.asarray(y)[sel], 1)[0])


def rise_over_baseline(t, y, window, baseline) -> float:
    """Largest ``y`` in ``window`` minus the mean of ``y`` over ``baseline`` [unit of y]."""
    return window_max(t, y, window) - window_mean(t, y, baseline)


def deviation_peak(t, y, baseline, window=None) -> int:
    """Index of the sample in ``window`` that deviates most from the ``baseline`` mean."""
    base = window_mean(t, y, baseline)
    sel = np.flatnonzero(mask(t, window))
    if sel.size == 0:
        raise MetricUndefined(f"no sample in the window {list(window)}")
    return int(sel[int(np.argmax(np.abs(np.asarray(y)[sel] - base)))])


def peak_lag(t, first, second, baseline, window=None) -> float:
    """Time of ``second``'s deviation peak minus that of ``first`` [s] (F1, Fig. 40)."""
    return float(t[deviation_peak(t, second, baseline, window)]
                 - t[deviation_peak(t, first, baseline, window)])


def error_at_peak_pct(t, trigger, output, reference, baseline, window=None) -> float:
    """``|output - reference| / |reference|`` [%] at ``trigger``'s deviation peak.

    ``reference`` is a level or an array (the reference signal).
    """
    k = deviation_peak(t, trigger, baseline, window)
    ref = float(np.asarray(reference)[k]) if np.ndim(reference) else float(reference)
    if ref == 0:
        raise MetricUndefined("the reference is zero at the peak")
    return 100.0 * abs(float(np.asarray(output)[k]) - ref) / abs(ref)


def cycle_growth(t, signals: Sequence[np.ndarray], cycles: Sequence[tuple[float, float]]) -> float:
    """Least-squares slope of the per-cycle maxima (over all ``signals``) per cycle [unit]."""
    peaks = [max(window_max(t, y, cycle) for y in signals) for cycle in cycles]
    return float(np.polyfit(np.arange(len(peaks)), peaks, 1)[0])


def first_change_delay(t, y, t_step: float) -> float:
    """Time [s] from ``t_step`` to the first sample of ``y`` that differs from its value there.

    The detection delay of a digital signal (thesis Fig. 37: "the 9ms delay before a change
    in speed is detected after a full torque command is issued"), exact to one sample; unlike
    :func:`hilqual.metrics.step_metrics`' ``delay_s``, no noise threshold.
    """
    k0 = int(np.searchsorted(t, t_step - 1e-9))
    if k0 >= len(t):
        raise MetricUndefined(f"the step at {t_step:g} s is after the record")
    y = np.asarray(y)
    changed = np.flatnonzero(y[k0:] != y[k0])
    if changed.size == 0:
        raise MetricUndefined("the signal never changes after the step")
    return float(t[k0 + changed[0]] - t[k0])


def moving_average(y, samples: int) -> np.ndarray:
    """Centred moving average over ``samples`` samples (shorter at the ends)."""
    import pandas as pd

    return pd.Series(np.asarray(y, dtype=float)).rolling(samples, center=True,
                                                         min_periods=1).mean().to_numpy()


@dataclass(frozen=True)
class Plateau:
    """A run of a constant reference: its level and the indices of its settled part."""

    level: float
    settled: np.ndarray
    start: int
    stop: int


def plateaus(t, reference, *, min_dwell_s: float = 0.3, settled_share: float = 0.5,
             guard_s: float = 0.0, window=None) -> list[Plateau]:
    """Runs of a constant ``reference`` at least ``min_dwell_s`` long, beginning in ``window``.

    The settled part is the last ``settled_share`` of each run, ending ``guard_s`` before the
    next change (so a smoothed output does not see the next step).
    """
    u = np.asarray(reference)
    dt = float(t[1] - t[0])
    min_len = int(min_dwell_s / dt)
    guard = int(math.ceil(guard_s / dt))
    edges = np.flatnonzero(np.diff(u) != 0) + 1
    starts, stops = np.r_[0, edges], np.r_[edges - guard, u.size]
    found = []
    for a, b in zip(starts, stops):
        if b - a >= min_len and (window is None or window[0] <= t[a] <= window[1]):
            found.append(Plateau(float(u[a]), np.arange(b - int(settled_share * (b - a)), b),
                                 int(a), int(b)))
    if not found:
        raise MetricUndefined("no plateau of the reference long enough")
    return found


def plateau_statistic(y, runs: Sequence[Plateau], statistic: str, *, above: float = -math.inf,
                      below: float = math.inf, levels: tuple[float, float] | None = None) -> float:
    """One statistic over the settled parts of ``runs``.

    ``max_abs_error``: the largest ``|mean(y) - level|`` [unit of y];
    ``max_rel_error_pct``: the largest ``|mean(y) - level| / |level|`` [%] (zero levels skipped);
    ``max_mean``: the largest ``mean(y)``; ``variation``: the largest peak-to-peak of ``y`` on
    plateaus with ``above < level <= below``; ``p2p_ratio``: peak-to-peak on the plateau at
    ``levels[0]`` over that at ``levels[1]``.
    """
    y = np.asarray(y)
    if statistic == "max_abs_error":
        return max(abs(float(np.mean(y[r.settled])) - r.level) for r in runs)
    if statistic == "max_rel_error_pct":
        errors = [100 * abs(float(np.mean(y[r.settled])) - r.level) / abs(r.level) for r in runs if r.level]
        if not errors:
            raise MetricUndefined("every plateau is at zero: relative error undefined")
        return max(errors)
    if statistic == "max_mean":
        return max(float(np.mean(y[r.settled])) for r in runs)
    if statistic == "variation":
        chosen = [float(np.ptp(y[r.settled])) for r in runs if above < r.level <= below]
        if not chosen:
            raise MetricUndefined("no plateau in the level range")
        return max(chosen)
    if statistic == "p2p_ratio":
        found = []
        for target in levels:
            match = [float(np.ptp(y[r.settled])) for r in runs if math.isclose(r.level, target, rel_tol=1e-6)]
            if not match:
                raise MetricUndefined(f"no plateau at {target:g}")
            found.append(match[0])
        return found[0] / found[1]
    raise ValueError(f"unknown plateau statistic {statistic!r}")
