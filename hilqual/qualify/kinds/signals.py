"""The kinds that read a signal's shape: step responses, chirps and their effort, delays,
noise and a sensor's spectrum, tracking errors, oscillations (:mod:`hilqual.metrics`)."""

from __future__ import annotations

import math

import numpy as np

from hilqual.metrics import (
    ChirpSchedule,
    chirp_metrics,
    effort_at_frequency,
    noise_share,
    oscillation_metrics,
    recovery_time,
    sensor_noise,
    step_metrics,
    tracking_error,
)
from hilqual.metrics import levels
from hilqual.qualify.kinds.context import NAN, Context, Missing, Spec, Value, step_windows

__all__ = ["step", "chirp", "effort", "delay", "noise", "spectrum", "tracking", "oscillation"]


def step(spec: Spec, ctx: Context) -> float:
    opts = spec.typed_options
    t, u, y = ctx.t, ctx.column(spec.input), ctx.column(spec.output)
    values = []
    for t_step, start, end in step_windows(spec, t, u):
        sel = (t >= start) & (t < end)
        result = step_metrics(t[sel], y[sel], u=u[sel], t_step=t_step, band=opts.band)
        value = getattr(result, opts.field)
        if not np.isfinite(value):
            raise Missing(result.reasons.get(opts.field, f"{opts.field} not measured") +
                           f" (step at {t_step:g} s)")
        values.append(value)
    return max(values, key=abs)


def _chirp_signal(ctx: Context, column: str | None):
    """The chirp signal spec that drives the port whose column is ``column``, or None."""
    if column is None:
        return None
    for key, signal in ctx.experiment.signals().items():
        port = key.split(".")[1] if key.startswith("ports.") else None
        if port and (column.endswith(f"_{port}_rad_s") or column.endswith(f"_{port}_pa")):
            if getattr(signal, "kind", None) == "chirp":
                return signal
    return None


def chirp(spec: Spec, ctx: Context) -> float:
    opts = spec.typed_options
    field = opts.field or spec.name
    chirp = _chirp_signal(ctx, spec.input)
    options = {k: v for k, v in (("f_min_hz", opts.f_min_hz), ("f_max_hz", opts.f_max_hz),
                                 ("segment_s", opts.segment_s)) if v is not None}
    options["coherence_min"] = opts.coherence_min
    if chirp is not None:
        options.setdefault("f_min_hz", min(chirp.f0, chirp.f1))
        options.setdefault("f_max_hz", max(chirp.f0, chirp.f1))
    window = spec.window or ((chirp.start, chirp.stop) if chirp is not None else None)
    sel = ctx.mask(window)
    fit = field == "second_order_fit_error_pct"
    result = chirp_metrics(ctx.t[sel], ctx.column(spec.input)[sel], ctx.column(spec.output)[sel],
                           fit=fit, **options)
    if fit:
        value, why = 100.0 * result.fit.fit_error, result.reason_for("fit_error")
    else:
        value, why = getattr(result, field), result.reason_for(field)
    if not np.isfinite(value):
        raise Missing(why or f"{field} not measured")
    return Value(float(value), detail=result)


def effort(spec: Spec, ctx: Context) -> float:
    opts = spec.typed_options
    frequency = ctx.done[opts.at_metric].value
    if not np.isfinite(frequency):
        raise Missing(f"{opts.at_metric} was not measured")
    chirp = _chirp_signal(ctx, spec.input)
    if chirp is None:
        raise Missing(f"input {spec.input!r} is not driven by a chirp")
    schedule = ChirpSchedule(chirp.f0, chirp.f1, chirp.start, chirp.stop - chirp.start,
                             "linear" if chirp.sweep == "linear" else "logarithmic")
    result = effort_at_frequency(ctx.t, ctx.column(spec.output), ctx.torque_limit, schedule,
                                 frequency, periods=opts.periods)
    return float(getattr(result, opts.field))


def delay(spec: Spec, ctx: Context) -> float:
    return levels.first_change_delay(ctx.t, ctx.column(spec.output), spec.typed_options.t_step)


def noise(spec: Spec, ctx: Context) -> float:
    opts = spec.typed_options
    full = opts.full_scale if opts.full_scale is not None else ctx.torque_limit
    result = noise_share(ctx.t, ctx.column(spec.output), full, window=spec.window,
                         detrend=opts.detrend)
    return float(result.share_pct)


def spectrum(spec: Spec, ctx: Context) -> float:
    opts = spec.typed_options
    full = opts.full_scale
    if full is None:
        full = ctx.rig.full_scale.get(spec.output, (ctx.rig.pressure_range, 0.0))[0]
    if not full:
        raise Missing(f"the full scale of {spec.output} is not known: give options.full_scale")
    result = sensor_noise(ctx.t, ctx.column(spec.output), full, window=spec.window,
                          min_line_hz=opts.min_line)
    value = {"peak_to_peak_share_pct": result.share_fs_pct, "line_low_hz": result.line_low_hz,
             "line_high_hz": result.line_high_hz}[opts.statistic]
    if not np.isfinite(value):
        raise Missing(f"fewer than two spectral lines at or above {opts.min_line:g} Hz")
    return float(value)


def _tracking_one(spec: Spec, ctx: Context, desired: str, achieved: str) -> float:
    opts = spec.typed_options
    sel, t = ctx.window_times(spec.window)
    d, a = ctx.column(desired)[sel], ctx.column(achieved)[sel]
    if opts.statistic == "recovery":
        return recovery_time(t, d, a, after=opts.after, tolerance=opts.tolerance)
    # one pair's errors on one window serve every tracking metric that reads them (a motor's
    # NRMSE and the worse motor's): computed once (the columns read above keep the frame, so
    # its id names no other while the memo lives)
    key = ("tracking", id(ctx.trace), desired, achieved,
           None if spec.window is None else tuple(spec.window))
    result = ctx.once(key, lambda: tracking_error(t, d, a))
    name = {"peak": "peak_error", "rms": "rms_error"}.get(opts.statistic, opts.statistic)
    value = getattr(result, name)
    if not np.isfinite(value):
        raise Missing(result.reasons.get(name, f"{name} not measured"))
    return float(value)


def tracking(spec: Spec, ctx: Context) -> float:
    pairs = [(spec.input, spec.output), *spec.typed_options.pairs]
    return max(_tracking_one(spec, ctx, d, a) for d, a in pairs)


def oscillation(spec: Spec, ctx: Context) -> float:
    opts = spec.typed_options
    kwargs = {k: float(v) for k, v in (("noise_sigmas", opts.noise_sigmas),
                                       ("min_amplitude", opts.min_amplitude)) if v is not None}
    # decay_time_s and frequency_hz of one signal and window are one fit: made once
    window = None if spec.window is None else tuple(spec.window)
    key = ("oscillation", spec.output, window, opts.smooth, tuple(sorted(kwargs.items())))
    result = ctx.once(key, lambda: oscillation_metrics(ctx.t, ctx.column(spec.output),
                                                       window=spec.window, **kwargs))
    if opts.field == "decay_time_s":
        wn, zeta = 2 * math.pi * result.natural_frequency_hz, result.damping_ratio
        value = 1.0 / (zeta * wn) if zeta > 0 and wn > 0 else NAN
        why = result.reasons.get("damping_ratio", "no decaying oscillation")
    else:
        value, why = getattr(result, opts.field), result.reasons.get(opts.field, "")
    if not np.isfinite(value):
        raise Missing(why or f"{opts.field}: no oscillation found")
    return float(value)
