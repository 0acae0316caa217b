"""The kinds that read a signal's level: peaks, minima, means and slopes over a window, and
the plateaus of steps and stairs (:mod:`hilqual.metrics.levels`)."""

from __future__ import annotations

import math

import numpy as np

from hilqual.metrics import levels
from hilqual.qualify.kinds.context import REACHED_SMOOTH_S, Context, Missing, Spec, Value, guard
from hilqual.units import pa_to_psi

__all__ = ["peak", "minimum", "mean", "slope", "steady_state"]


def peak(spec: Spec, ctx: Context) -> float:
    opts = spec.typed_options
    columns = list(opts.columns or [spec.output])
    t, window, baseline = ctx.t, spec.window, opts.baseline
    if opts.statistic == "max":
        return max(levels.window_max(t, ctx.column(c), window) for c in columns)
    if opts.statistic == "abs_max":
        return max(levels.window_abs_max(t, ctx.column(c), window) for c in columns)
    if opts.statistic == "rise":
        return levels.rise_over_baseline(t, ctx.column(spec.output), window, baseline)
    if opts.statistic == "cycle_growth":
        return levels.cycle_growth(t, [ctx.column(c) for c in columns], opts.cycles)
    if opts.statistic == "peak_lag":
        return levels.peak_lag(t, ctx.column(columns[0]), ctx.column(columns[1]), baseline, window)
    reference = opts.reference if opts.reference is not None else ctx.column(spec.input)
    return levels.error_at_peak_pct(t, ctx.column(columns[0]), ctx.column(spec.output),
                                    reference, baseline, window)


def minimum(spec: Spec, ctx: Context) -> float:
    return levels.window_min(ctx.t, ctx.column(spec.output), spec.window)


def mean(spec: Spec, ctx: Context) -> float:
    y = ctx.column(spec.output)
    minus = spec.typed_options.minus
    if minus is not None:
        y = y - ctx.column(minus)
    return levels.window_mean(ctx.t, y, spec.window)


def slope(spec: Spec, ctx: Context) -> float:
    return levels.window_slope(ctx.t, ctx.column(spec.output), spec.window)


def _holdable(runs, y, t) -> tuple[list, str]:
    """Plateaus whose level the output reached (Q1: a stair above the highest pressure
    reached at that flow is reported, not counted), and a note naming the others."""
    dt = float(t[1] - t[0])
    smooth = levels.moving_average(y, max(1, int(round(REACHED_SMOOTH_S / dt))))
    # over the settled parts only: a port that starts at its first set point has not reached it
    reached = float(np.max(smooth[np.concatenate([r.settled for r in runs])]))
    kept = [r for r in runs if r.level <= reached]
    left = [r for r in runs if r.level > reached]
    note = ""
    if left:
        note = ("not counted (set point above the highest pressure reached, "
                f"{pa_to_psi(reached):.0f} psi): "
                + ", ".join(f"{pa_to_psi(r.level):.0f} psi" for r in left))
    return kept, note


def steady_state(spec: Spec, ctx: Context) -> float | Value:
    opts = spec.typed_options
    y = ctx.column(spec.output)
    if opts.windows is not None:
        a, b = (levels.window_peak_to_peak(ctx.t, y, w) for w in opts.windows)
        return a / b
    runs = levels.plateaus(ctx.t, ctx.column(spec.input), min_dwell_s=opts.min_dwell,
                           settled_share=opts.settled_share, guard_s=guard(spec),
                           window=spec.window)
    note = ""
    if opts.holdable_only:
        runs, note = _holdable(runs, y, ctx.t)
        if not runs:
            raise Missing(note)
    value = levels.plateau_statistic(
        y, runs, opts.statistic, above=-math.inf if opts.above is None else opts.above,
        below=math.inf if opts.below is None else opts.below, levels=opts.levels)
    return Value(value, note) if note else value
