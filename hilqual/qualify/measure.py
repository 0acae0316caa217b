"""An experiment's ``[[metrics]]`` computed from its trace: specs mapped to metric calls.

Every value is computed by :mod:`hilqual.metrics`; this module only picks the trace columns
and the window a spec names, reads its typed options (:mod:`hilqual.qualify.options`,
validated when the catalogue loaded), calls the metric function, and converts the SI result
into the unit of the metric name's suffix (``_psi``, ``_hz``, ``_normalized`` ...).
:func:`measure` walks the specs in file order; a metric may use one measured before it
(``options.at_metric``, ``options.of``).  A value that cannot be measured is NaN with the
reason (its criterion becomes an ``error``):

- a column the rig does not provide: "not provided by this rig";
- a pressure sensor at its full scale anywhere the metric reads: "clipped at 3000 psi full
  scale for N samples" -- a clipped reading bounds the true value from below only, so no
  band can be judged on it (``Measurement.clipped``);
- the metric is not defined on the record (no step, no oscillation, ...): its reason.

Kinds (options in :mod:`hilqual.qualify.options`): ``step``, ``chirp``, ``effort``, ``delay``,
``noise``, ``tracking``, ``peak``, ``min``, ``mean``, ``slope``, ``steady_state``,
``oscillation``, ``rig_parameter``, ``compare_reference``, ``emulation``.

The module is longer than 450 lines because it maps every one of the fifteen metric kinds
to its metric call in one place (one function per kind, as the table of kinds reads).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from hilqual.catalogue.schema import Experiment, MetricSpec
from hilqual.errors import TraceError
from hilqual.metrics import (
    ChirpSchedule,
    chirp_metrics,
    effort_at_frequency,
    noise_share,
    sensor_noise,
    oscillation_metrics,
    recovery_time,
    step_metrics,
    tracking_error,
)
from hilqual.metrics import levels
from hilqual.metrics.health import full_scale_samples
from hilqual.metrics.levels import MetricUndefined
from hilqual.qualify.reference import BACKHOE_DATA, load_reference_trace
from hilqual.qualify.rigview import RigView
from hilqual.units import convert, metric_si_unit, metric_unit, pa_to_psi

__all__ = ["Measurement", "measure", "measure_one", "KIND_FUNCTIONS"]

NAN = float("nan")
#: time before a step that its analysis window starts [s]
STEP_LEAD_S = 0.5
#: centred moving average that gives "the highest pressure reached" on the settled parts of
#: the stairs (Q1's holdable stairs) [s]
REACHED_SMOOTH_S = 0.05
#: the memo key of the experiment's environment built on the rig (emulation metrics)
_ENVIRONMENT = "environment"


@dataclass(frozen=True)
class Measurement:
    """One metric value in the unit of its name, with the reason when it is NaN.

    ``clipped``: NaN because a sensor it reads was at its full scale.  ``note``: what the
    value leaves out (e.g. a stair the rig cannot hold, reported not counted).
    """

    value: float
    unit: str
    reason: str = ""
    clipped: bool = False
    note: str = ""
    #: what the metric function returned beside the value (a chirp's frequency response),
    #: for the run folder; not part of results.json
    detail: Any = field(default=None, compare=False, repr=False)

    def to_dict(self) -> dict:
        value = None if not math.isfinite(self.value) else float(self.value)
        out = {"value": value, "unit": self.unit}
        if self.reason:
            out["reason"] = self.reason
        if self.note:
            out["note"] = self.note
        return out


class _Missing(Exception):
    """The metric cannot be measured from this trace (NaN with this reason)."""


@dataclass(frozen=True)
class _Value:
    """A kind's value with what goes beside it (a note, the metric function's result)."""

    value: float
    note: str = ""
    detail: Any = None


@dataclass(frozen=True)
class _Context:
    experiment: Experiment
    trace: pd.DataFrame
    rig: RigView
    done: Mapping[str, Measurement]
    memo: dict = field(default_factory=dict)   # results shared by the metrics of one measure()

    @property
    def t(self) -> np.ndarray:
        return self.trace["time_s"].to_numpy()

    def column(self, name: str | None) -> np.ndarray:
        if name is None:
            raise _Missing("the metric needs a trace column (input/output)")
        if name not in self.trace.columns:
            raise _Missing(f"trace column {name!r} not provided by this rig")
        return self.trace[name].to_numpy()

    def mask(self, window) -> np.ndarray:
        t = self.t
        if window is None:
            return np.ones(t.size, bool)
        return (t >= window[0]) & (t <= window[1])

    @property
    def torque_limit(self) -> float:
        if self.rig.torque_limit is None:
            raise _Missing("the rig does not state its available torque")
        return self.rig.torque_limit


def _guard(spec: MetricSpec) -> float:
    """Time [s] a centred moving average (``smooth``) reaches ahead: plateaus and step
    windows end this much before the next reference change, so it does not leak in."""
    smooth = spec.typed_options.smooth
    return 0.5 * smooth + 0.001 if smooth is not None else 0.0


def _step_windows(spec: MetricSpec, t: np.ndarray, u: np.ndarray) -> list[tuple[float, float, float]]:
    """(t_step, start, end) of each step's analysis window: ``STEP_LEAD_S`` before it to
    ``span`` after it or the next change of the input (less the smoothing guard)."""
    opts = spec.typed_options
    out = []
    for t_step in opts.t_step:
        later = np.flatnonzero((t > t_step) & (np.r_[False, np.diff(u) != 0]))
        end = min(t_step + opts.span, t[later[0]] - _guard(spec) if later.size else math.inf)
        out.append((t_step, t_step - STEP_LEAD_S, end))
    return out


# ---------------------------------------------------------------------------- kinds
def _step(spec: MetricSpec, ctx: _Context) -> float:
    opts = spec.typed_options
    t, u, y = ctx.t, ctx.column(spec.input), ctx.column(spec.output)
    values = []
    for t_step, start, end in _step_windows(spec, t, u):
        sel = (t >= start) & (t < end)
        result = step_metrics(t[sel], y[sel], u=u[sel], t_step=t_step, band=opts.band)
        value = getattr(result, opts.field)
        if not np.isfinite(value):
            raise _Missing(result.reasons.get(opts.field, f"{opts.field} not measured") +
                           f" (step at {t_step:g} s)")
        values.append(value)
    return max(values, key=abs)


def _chirp_signal(ctx: _Context, column: str | None):
    """The chirp signal spec that drives the port whose column is ``column``, or None."""
    if column is None:
        return None
    for key, signal in ctx.experiment.signals().items():
        port = key.split(".")[1] if key.startswith("ports.") else None
        if port and (column.endswith(f"_{port}_rad_s") or column.endswith(f"_{port}_pa")):
            if getattr(signal, "kind", None) == "chirp":
                return signal
    return None


def _chirp(spec: MetricSpec, ctx: _Context) -> float:
    opts = spec.typed_options
    field = opts.field or spec.name
    chirp = _chirp_signal(ctx, spec.input)
    options = {k: v for k, v in (("f_min_hz", opts.f_min_hz), ("f_max_hz", opts.f_max_hz),
                                 ("segment_s", opts.segment_s)) if v is not None}
    if opts.coherence_min != 0.8:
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
        raise _Missing(why or f"{field} not measured")
    return _Value(float(value), detail=result)


def _effort(spec: MetricSpec, ctx: _Context) -> float:
    opts = spec.typed_options
    frequency = ctx.done[opts.at_metric].value
    if not np.isfinite(frequency):
        raise _Missing(f"{opts.at_metric} was not measured")
    chirp = _chirp_signal(ctx, spec.input)
    if chirp is None:
        raise _Missing(f"input {spec.input!r} is not driven by a chirp")
    schedule = ChirpSchedule(chirp.f0, chirp.f1, chirp.start, chirp.stop - chirp.start,
                             "linear" if chirp.sweep == "linear" else "logarithmic")
    result = effort_at_frequency(ctx.t, ctx.column(spec.output), ctx.torque_limit, schedule,
                                 frequency, periods=opts.periods)
    return float(getattr(result, opts.field))


def _delay(spec: MetricSpec, ctx: _Context) -> float:
    return levels.first_change_delay(ctx.t, ctx.column(spec.output), spec.typed_options.t_step)


def _noise(spec: MetricSpec, ctx: _Context) -> float:
    opts = spec.typed_options
    full = opts.full_scale if opts.full_scale is not None else ctx.torque_limit
    result = noise_share(ctx.t, ctx.column(spec.output), full, window=spec.window,
                         detrend=opts.detrend)
    return float(result.share_pct)


def _spectrum(spec: MetricSpec, ctx: _Context) -> float:
    opts = spec.typed_options
    full = opts.full_scale
    if full is None:
        full = ctx.rig.full_scale.get(spec.output, (ctx.rig.pressure_range, 0.0))[0]
    if not full:
        raise _Missing(f"the full scale of {spec.output} is not known: give options.full_scale")
    result = sensor_noise(ctx.t, ctx.column(spec.output), full, window=spec.window,
                          min_line_hz=opts.min_line)
    value = {"peak_to_peak_share_pct": result.share_fs_pct, "line_low_hz": result.line_low_hz,
             "line_high_hz": result.line_high_hz}[opts.statistic]
    if not np.isfinite(value):
        raise _Missing(f"fewer than two spectral lines at or above {opts.min_line:g} Hz")
    return float(value)


def _tracking_one(spec: MetricSpec, ctx: _Context, desired: str, achieved: str) -> float:
    opts = spec.typed_options
    sel = ctx.mask(spec.window)
    t, d, a = ctx.t[sel], ctx.column(desired)[sel], ctx.column(achieved)[sel]
    if opts.statistic == "recovery":
        return recovery_time(t, d, a, after=opts.after, tolerance=opts.tolerance)
    result = tracking_error(t, d, a)
    name = {"peak": "peak_error", "rms": "rms_error"}.get(opts.statistic, opts.statistic)
    value = getattr(result, name)
    if not np.isfinite(value):
        raise _Missing(result.reasons.get(name, f"{name} not measured"))
    return float(value)


def _tracking(spec: MetricSpec, ctx: _Context) -> float:
    pairs = [(spec.input, spec.output), *spec.typed_options.pairs]
    return max(_tracking_one(spec, ctx, d, a) for d, a in pairs)


def _peak(spec: MetricSpec, ctx: _Context) -> float:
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


def _min(spec: MetricSpec, ctx: _Context) -> float:
    return levels.window_min(ctx.t, ctx.column(spec.output), spec.window)


def _mean(spec: MetricSpec, ctx: _Context) -> float:
    y = ctx.column(spec.output)
    minus = spec.typed_options.minus
    if minus is not None:
        y = y - ctx.column(minus)
    return levels.window_mean(ctx.t, y, spec.window)


def _slope(spec: MetricSpec, ctx: _Context) -> float:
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


def _steady_state(spec: MetricSpec, ctx: _Context) -> float | _Value:
    opts = spec.typed_options
    y = ctx.column(spec.output)
    if opts.windows is not None:
        a, b = (levels.window_peak_to_peak(ctx.t, y, w) for w in opts.windows)
        return a / b
    runs = levels.plateaus(ctx.t, ctx.column(spec.input), min_dwell_s=opts.min_dwell,
                           settled_share=opts.settled_share, guard_s=_guard(spec),
                           window=spec.window)
    note = ""
    if opts.holdable_only:
        runs, note = _holdable(runs, y, ctx.t)
        if not runs:
            raise _Missing(note)
    value = levels.plateau_statistic(
        y, runs, opts.statistic, above=-math.inf if opts.above is None else opts.above,
        below=math.inf if opts.below is None else opts.below, levels=opts.levels)
    return _Value(value, note) if note else value


def _oscillation(spec: MetricSpec, ctx: _Context) -> float:
    opts = spec.typed_options
    kwargs = {k: float(v) for k, v in (("noise_sigmas", opts.noise_sigmas),
                                       ("min_amplitude", opts.min_amplitude)) if v is not None}
    # decay_time_s and frequency_hz of one signal and window are one fit: made once
    window = None if spec.window is None else tuple(spec.window)
    key = ("oscillation", spec.output, window, opts.smooth, tuple(sorted(kwargs.items())))
    if key not in ctx.memo:
        ctx.memo[key] = oscillation_metrics(ctx.t, ctx.column(spec.output), window=spec.window,
                                            **kwargs)
    result = ctx.memo[key]
    if opts.field == "decay_time_s":
        wn, zeta = 2 * math.pi * result.natural_frequency_hz, result.damping_ratio
        value = 1.0 / (zeta * wn) if zeta > 0 and wn > 0 else NAN
        why = result.reasons.get("damping_ratio", "no decaying oscillation")
    else:
        value, why = getattr(result, opts.field), result.reasons.get(opts.field, "")
    if not np.isfinite(value):
        raise _Missing(why or f"{opts.field}: no oscillation found")
    return float(value)


def _pint_unit(unit: str) -> str:
    return {"%": "percent", "1": "dimensionless"}.get(unit, unit)


def _rig_parameter(spec: MetricSpec, ctx: _Context) -> float:
    opts = spec.typed_options
    try:
        value = sum(ctx.rig[k] for k in opts.keys) * opts.times
        if opts.minus_parameter is not None:
            value -= ctx.rig[opts.minus_parameter]
    except KeyError as exc:
        raise _Missing(str(exc).strip("'\"")) from None
    if opts.from_unit is not None:
        return float(convert(value, opts.from_unit, _pint_unit(metric_unit(spec.name))))
    return value


def _compare_reference(spec: MetricSpec, ctx: _Context) -> float:
    """Peak of ``output`` in ``window`` over the peak of the reference trace's column.

    The reference is read with its provenance (:func:`hilqual.qualify.reference.load_reference_trace`);
    a synthetic one, or one that fails validation, gives NaN with the reason.
    """
    opts = spec.typed_options
    path = BACKHOE_DATA / "traces" / opts.reference
    if not path.is_file():
        raise _Missing(f"no measured or digitised reference {opts.reference} in "
                       "reference_data/backhoe/traces/ (a synthetic trace is refused for "
                       "fidelity verdicts)")
    try:
        reference = load_reference_trace(path)
    except TraceError as exc:
        raise _Missing(f"reference refused: {exc}") from None
    if reference.kind == "synthetic":
        raise _Missing(f"reference {opts.reference} is synthetic: refused for fidelity verdicts")
    # the sidecar's [compare] columns map reference columns to emulation columns
    mapped = [ref for ref, emulated in reference.columns.items() if emulated == spec.output]
    column = opts.reference_column or (mapped[0] if mapped else spec.output)
    if column not in reference.frame.columns:
        raise _Missing(f"reference {opts.reference} has no column {column!r}")
    measured = levels.window_max(ctx.t, ctx.column(spec.output), spec.window)
    return measured / float(reference.frame[column].max())


def _emulation(spec: MetricSpec, ctx: _Context) -> float:
    """A closed-form figure of the experiment's environment on the rig
    (:func:`hilqual.environments.feasibility.emulation_figures`); ``at`` (a time) reads the
    backhoe's moment arm off the trace at that instant."""
    from hilqual.environments.dispatch import make_environment_on_rig
    from hilqual.environments.feasibility import emulation_figures

    opts = spec.typed_options
    spec_env = ctx.experiment.environment
    if spec_env is None:
        raise _Missing("the experiment has no [environment]")
    if ctx.rig.rig is None:
        raise _Missing("closed-form emulation figures need the twin's rig file")
    environment = ctx.memo.get(_ENVIRONMENT)
    if environment is None:
        environment = make_environment_on_rig(spec_env.kind, spec_env.parameters, ctx.rig.rig,
                                              file=ctx.experiment.source)
        ctx.memo[_ENVIRONMENT] = environment
    arm = None
    if opts.at is not None:
        index = int(np.searchsorted(ctx.t, opts.at))
        arm = float(ctx.column("env_moment_arm_m")[min(index, ctx.t.size - 1)])
    figures = emulation_figures(environment, ctx.rig.rig, moment_arm_m=arm)
    if opts.quantity not in figures:
        raise _Missing(f"{opts.quantity} does not apply to {spec_env.kind}")
    return figures[opts.quantity]


KIND_FUNCTIONS: dict[str, Callable[[MetricSpec, _Context], Any]] = {
    "step": _step, "chirp": _chirp, "effort": _effort, "delay": _delay, "noise": _noise,
    "spectrum": _spectrum, "tracking": _tracking, "peak": _peak, "min": _min, "mean": _mean, "slope": _slope,
    "steady_state": _steady_state, "oscillation": _oscillation,
    "rig_parameter": _rig_parameter, "compare_reference": _compare_reference,
    "emulation": _emulation,
}
#: kinds whose value is already in the metric's unit (no SI conversion)
_NO_CONVERSION = ("rig_parameter", "emulation")


# ----------------------------------------------------------------------- the mapping
def _windows_read(spec: MetricSpec, ctx: _Context) -> list[tuple[float, float]]:
    """The time ranges a metric reads (for the clipping check)."""
    opts = spec.typed_options
    if spec.kind == "step" and spec.input in ctx.trace.columns:
        return [(a, b) for _, a, b in _step_windows(spec, ctx.t, ctx.column(spec.input))]
    if spec.kind == "steady_state" and opts.windows is not None:
        return list(opts.windows)
    windows = [spec.window or (-math.inf, math.inf)]
    if spec.kind == "peak" and opts.statistic in ("rise", "peak_lag", "error_at_peak_pct"):
        windows.append(opts.baseline)
    if spec.kind == "peak" and opts.statistic == "cycle_growth":
        windows = list(opts.cycles)
    return windows


def _clipping(spec: MetricSpec, ctx: _Context) -> str | None:
    """Why the metric reads a clipped sensor, or None."""
    t = ctx.t
    for column in spec.columns():
        if column not in ctx.rig.full_scale or column not in ctx.trace.columns:
            continue
        scale, tolerance = ctx.rig.full_scale[column]
        at_limit = full_scale_samples(ctx.trace[column].to_numpy(), full_scale=scale,
                                      tolerance=tolerance)
        read = np.zeros(t.size, dtype=bool)
        for a, b in _windows_read(spec, ctx):
            read |= (t >= a) & (t <= b)
        n = int((at_limit & read).sum())
        if n:
            return (f"clipped at {pa_to_psi(scale):.0f} psi full scale for {n} samples of "
                    f"{column}")
    return None


def _smoothed(trace: pd.DataFrame, spec: MetricSpec) -> pd.DataFrame:
    """A copy of ``trace`` whose output/columns pass a centred moving average (``smooth``)."""
    dt = float(trace["time_s"].iloc[1] - trace["time_s"].iloc[0])
    samples = max(1, int(round(spec.typed_options.smooth / dt)))
    names = {c for c in [spec.output, *(getattr(spec.typed_options, "columns", None) or [])]
             if c in trace.columns}
    trace = trace.copy()
    for name in names:
        trace[name] = levels.moving_average(trace[name].to_numpy(), samples)
    return trace


def _derived(spec: MetricSpec, done: Mapping[str, Measurement]) -> float:
    opts = spec.typed_options
    a, b = (done[name].value for name in opts.of)
    if opts.op == "ratio":
        return a / b if b else NAN
    return a - b


def measure_one(spec: MetricSpec, experiment: Experiment, trace: pd.DataFrame, rig: RigView,
                done: Mapping[str, Measurement], memo: dict | None = None) -> Measurement:
    """One metric of ``trace``; a metric that cannot be measured is NaN with the reason.

    ``memo``: results that the metrics of one trace share (:func:`measure` passes one)."""
    memo = {} if memo is None else memo
    opts = spec.typed_options
    unit = metric_unit(spec.name)
    if opts.of is not None:
        missing = [n for n in opts.of if not np.isfinite(done[n].value)]
        if missing:
            clipped = any(done[n].clipped for n in missing)
            return Measurement(NAN, unit, f"{', '.join(missing)} not measured", clipped)
        value, note, detail = _derived(spec, done), "", None
    else:
        ctx = _Context(experiment, trace, rig, done, memo)
        clipped = _clipping(spec, ctx)
        if clipped is not None:
            return Measurement(NAN, unit, clipped, clipped=True)
        if opts.smooth is not None:
            ctx = _Context(experiment, _smoothed(trace, spec), rig, done, memo)
        try:
            value = KIND_FUNCTIONS[spec.kind](spec, ctx)
        except (_Missing, MetricUndefined) as why:
            return Measurement(NAN, unit, str(why))
        except (TraceError, ValueError, IndexError) as exc:
            return Measurement(NAN, unit, f"{spec.kind}: {exc}")
        value, note, detail = ((value.value, value.note, value.detail)
                               if isinstance(value, _Value) else (value, "", None))
        si = metric_si_unit(unit)
        if spec.kind not in _NO_CONVERSION and si is not None:
            value = float(convert(value, si, _pint_unit(unit)))
    if not np.isfinite(value):
        return Measurement(NAN, unit, f"{spec.name} is not finite")
    return Measurement(float(value), unit, note=note, detail=detail)


def measure(experiment: Experiment, trace: pd.DataFrame, rig: RigView, *,
            environment=None) -> dict[str, Measurement]:
    """Every ``[[metrics]]`` entry of ``experiment`` on ``trace``, in file order.

    ``environment``: the experiment's environment built on ``rig.rig`` (the one the run's
    scenario held), so the ``emulation`` metrics need not build it again.
    """
    done: dict[str, Measurement] = {}
    memo: dict = {} if environment is None else {_ENVIRONMENT: environment}
    for spec in experiment.metrics:
        done[spec.name] = measure_one(spec, experiment, trace, rig, done, memo)
    return done
