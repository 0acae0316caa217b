"""Tolerance tubes: is a trace inside the tube around a reference trace, and where does it leave.

The tube is built as the Modelica Association's CSV-compare tool builds it (its *rectangle*
algorithm; LBNL's *funnel* builds the same tube): around every point of the reference a
rectangle of half-width ``time_tolerance`` [s] and half-height ``value_tolerance`` [signal
units]; the tube is the region the rectangle sweeps as its centre runs along the reference
(linear between samples).  At time ``t`` its edges are::

    upper(t) = max{ y_ref(s) : |s - t| <= time_tolerance } + value_tolerance
    lower(t) = min{ y_ref(s) : |s - t| <= time_tolerance } - value_tolerance

Where the reference steps, the tube is open over the whole step from ``time_tolerance``
before it to ``time_tolerance`` after it, with the rectangle's corners at the step's corners: a
run that steps up to ``time_tolerance`` sooner or later stays inside.  A tube drawn as
``y_ref(t) ± value_tolerance``, or from the samples of a window rounded to whole samples, gets
exactly these corners wrong.

The extreme of a piecewise-linear reference over a window is at one of its samples inside the
window or at one of the window's ends: both are taken (the samples' extreme from a sparse
table, O(n log w) for windows of w samples), so the tube is exact at any time, on any time
base.  A run sample outside the reference's time span widened by the time tolerance is
outside (the tube is not defined there), and so is one that is NaN; a run that ends (or
starts) more than the time tolerance before (after) the reference leaves there.

NRMSE is the RMS of ``run - reference`` (the reference interpolated at the run's samples, over
the time both cover) over the reference's range ``max - min``, in per cent.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hilqual.errors import TraceError
from hilqual.metrics._common import SIGNAL_UNIT, MetricResult, metric
from hilqual.metrics._validate import as_signal, as_time

__all__ = ["TubeResult", "tube_bounds", "tube_compare"]


def _window_extreme(y: np.ndarray, lo: np.ndarray, hi: np.ndarray, op) -> np.ndarray:
    """``op``-reduction (np.maximum or np.minimum) of ``y[lo:hi]`` per window; ±inf where a
    window holds no sample.  A sparse table, one level at a time: level j holds the extreme
    of ``y[i : i + 2**j]``; a window of length L is two overlapping windows of 2**k <= L."""
    empty = -np.inf if op is np.maximum else np.inf
    out = np.full(lo.shape, empty)
    length = hi - lo
    has = length > 0
    if not has.any():
        return out
    k = np.frexp(np.maximum(length, 1).astype(float))[1] - 1   # floor(log2 L), exact
    level = y
    for j in range(int(k[has].max()) + 1):
        chosen = has & (k == j)
        if chosen.any():
            out[chosen] = op(level[lo[chosen]], level[hi[chosen] - (1 << j)])
        level = op(level[:-(1 << j)], level[(1 << j):]) if level.size > (1 << j) else level
    return out


def tube_bounds(t_ref, y_ref, t, *, time_tolerance: float, value_tolerance: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """The tube's ``(lower, upper)`` edges at the times ``t`` [s] (see the module docstring).

    ``t_ref`` strictly increasing [s], ``y_ref`` finite; ``t`` sorted.  At a time whose
    window misses the reference (more than ``time_tolerance`` outside its span) the edges
    are the nearest end's rectangle.
    """
    if time_tolerance < 0 or value_tolerance < 0:
        raise ValueError("tube tolerances must be >= 0")
    t_ref, y_ref, t = (np.asarray(v, dtype=float) for v in (t_ref, y_ref, t))
    lo = np.searchsorted(t_ref, t - time_tolerance, side="left")
    hi = np.searchsorted(t_ref, t + time_tolerance, side="right")
    ends = (np.interp(t - time_tolerance, t_ref, y_ref), np.interp(t + time_tolerance, t_ref, y_ref))
    upper = np.maximum(np.maximum(*ends), _window_extreme(y_ref, lo, hi, np.maximum))
    lower = np.minimum(np.minimum(*ends), _window_extreme(y_ref, lo, hi, np.minimum))
    return lower - value_tolerance, upper + value_tolerance


@dataclass(frozen=True, eq=False)
class TubeResult(MetricResult):
    """A run against the tube around a reference.

    Attributes
    ----------
    passed : bool
        Every run sample inside the tube, and the run covers the reference's time span.
    n_outside : int
        Run samples outside.
    outside_pct : float
        Share of the run's samples outside [%].
    max_excess : float
        Largest distance of a run sample outside the tube [signal units] (0 when inside; inf
        for a NaN sample).
    nrmse_pct : float
        RMS of ``run - reference`` over the reference's range [%] (nan: constant reference).
    first_exit_s : float
        Time of the first run sample outside [s]: where the run leaves (nan when inside).
    first_exit_value, first_exit_reference, first_exit_edge : float
        There: the run's value, the reference's (interpolated) and the tube edge it crossed
        [signal units] (nan when inside or where the tube is not defined).
    first_exit_side : str
        ``"above"``, ``"below"``, ``"nan"``, ``"outside the reference's time span"``, or
        ``"ends early"`` / ``"starts late"`` (the run does not cover the reference); ``""``.
    max_excess_s : float
        Time of the largest excess [s] (nan when inside).
    time_tolerance, value_tolerance : float
        The tube's half-width [s] and half-height [signal units].
    """

    passed: bool
    n_outside: int
    outside_pct: float = metric("%", "tube_outside_pct")
    max_excess: float = metric(SIGNAL_UNIT, "tube_max_excess")
    nrmse_pct: float = metric("%", "tube_nrmse_pct")
    first_exit_s: float = metric("s", "tube_first_exit_s")
    first_exit_value: float = float("nan")
    first_exit_reference: float = float("nan")
    first_exit_edge: float = float("nan")
    first_exit_side: str = ""
    max_excess_s: float = float("nan")
    time_tolerance: float = 0.0
    value_tolerance: float = 0.0


def _excess(t_ref, y_ref, t, y, dt, dy) -> tuple[np.ndarray, np.ndarray, str]:
    """Per run sample: how far outside the tube (<= 0 inside), the edge nearest, and why a
    sample is outside when the tube does not reach it."""
    lower, upper = tube_bounds(t_ref, y_ref, t, time_tolerance=dt, value_tolerance=dy)
    excess = np.maximum(y - upper, lower - y)
    edge = np.where(y > upper, upper, lower)
    beyond = (t < t_ref[0] - dt) | (t > t_ref[-1] + dt)
    excess[np.isnan(y) | beyond] = np.inf
    edge[np.isnan(y) | beyond] = np.nan
    return excess, edge, beyond


def _first_exit(t_ref, t, y, excess, edge, beyond, dt) -> tuple[int, str]:
    """The run sample where the run leaves the tube and how (``(-1, "")``: it stays inside).

    The first sample outside, unless the run stops covering the reference before it: a run
    starting more than ``dt`` late leaves at its first sample, one ending more than ``dt``
    early at its last."""
    outside = np.flatnonzero(excess > 0)
    if t[0] > t_ref[0] + dt:
        return 0, "starts late"
    if outside.size:
        k = int(outside[0])
        return k, ("outside the reference's time span" if beyond[k] else "nan" if np.isnan(y[k])
                   else "above" if y[k] > edge[k] else "below")
    if t[-1] < t_ref[-1] - dt:
        return t.size - 1, "ends early"
    return -1, ""


def _nrmse(t_ref, y_ref, t, y, reference) -> tuple[float, dict]:
    covered = (t >= t_ref[0]) & (t <= t_ref[-1]) & np.isfinite(y)
    span = float(np.ptp(y_ref))
    if span > 0 and covered.any():
        rms = float(np.sqrt(np.mean((y[covered] - reference[covered]) ** 2)))
        return 100.0 * rms / span, {}
    return float("nan"), {"tube_nrmse_pct": "the reference is constant: its range is 0"
                          if span == 0 else "the run and the reference share no time"}


def tube_compare(t_ref, y_ref, t_run, y_run, *, time_tolerance: float,
                 value_tolerance: float, unit: str = "", ref_name: str = "reference",
                 run_name: str = "run") -> TubeResult:
    """Compare a run with the tube around a reference (see the module docstring).

    Parameters
    ----------
    t_ref, y_ref : array_like
        Reference time [s] (strictly increasing) and values (finite) [signal units].
    t_run, y_run : array_like
        Run time [s] (strictly increasing) and values (NaN allowed: outside).
    time_tolerance : float
        Half-width of the rectangle [s].
    value_tolerance : float
        Half-height of the rectangle [signal units].

    Raises
    ------
    TraceError
        A bad time vector, a reference that is not finite, lengths that differ.
    """
    from hilqual import citations

    citations.register("ModelicaCsvCompare")
    dt, dy = float(time_tolerance), float(value_tolerance)
    t_r = as_time(t_ref, f"{ref_name} time")
    y_r = as_signal(y_ref, t_r, ref_name)
    t = as_time(t_run, f"{run_name} time", min_samples=1)
    y = np.asarray(y_run, dtype=float).ravel()
    if y.size != t.size:
        raise TraceError(f"has {y.size} samples, its time {t.size}", key=run_name)
    excess, edge, beyond = _excess(t_r, y_r, t, y, dt, dy)
    reference = np.interp(t, t_r, y_r)
    k, side = _first_exit(t_r, t, y, excess, edge, beyond, dt)
    n_out = int(np.count_nonzero(excess > 0))
    worst = int(np.argmax(excess))
    nrmse, reasons = _nrmse(t_r, y_r, t, y, reference)
    nan = float("nan")
    return TubeResult(
        passed=not side, n_outside=n_out, outside_pct=100.0 * n_out / t.size,
        max_excess=float(excess[worst]) if n_out else 0.0, nrmse_pct=nrmse,
        first_exit_s=float(t[k]) if side else nan,
        first_exit_value=float(y[k]) if side else nan,
        first_exit_reference=float(reference[k]) if side else nan,
        first_exit_edge=float(edge[k]) if side and excess[k] > 0 else nan,
        first_exit_side=side, max_excess_s=float(t[worst]) if n_out else nan,
        time_tolerance=dt, value_tolerance=dy, reasons=reasons, unit=unit)
