"""An experiment's ``[[metrics]]`` computed from its trace (DESIGN.md §6 and §9).

:func:`measure` walks the metric specs in file order and returns ``{name: Measurement}``;
a metric may use one measured before it (``options.at_metric``, ``options.of``).  Every
kind maps to the functions of :mod:`hilqual.metrics`; the value is converted from SI to the
unit of the metric name's suffix (``_psi``, ``_hz``, ``_normalized`` ...) at the end.  A value
that cannot be measured is NaN with the reason (the criterion becomes an ``error``).

Kinds and their options (times as unit strings, e.g. ``"2 s"``):

=================  ==========================================================================
``step``           ``t_step`` (one time or a list: the worst of several steps is kept), ``band``
                   (settling band, fraction of the step, default 0.02), ``field`` (a
                   :class:`~hilqual.metrics.StepMetrics` field, default ``settling_time_s``),
                   ``span`` (analysis window after each step, default 1.5 s)
``chirp``          ``field`` (default: the metric name; ``second_order_fit_error_pct`` = the
                   fit's relative error in %); ``f_min_hz``/``f_max_hz`` default the chirp's
``effort``         ``at_metric`` (a frequency metric measured before), ``periods`` (2), ``field``
                   (``peak_share_pct``); available = the rig's torque limit
``delay``          ``t_step``: time from ``t_step`` to the first change of ``output``
``noise``          ``full_scale`` (default the torque limit); std share of it in ``window``
``tracking``       ``statistic`` = ``peak`` | ``rms`` | ``nrmse_pct`` (rms / range of
                   desired) | ``relative_rms_pct`` (rms / rms of desired: the error as a
                   share of the demanded value) | ``recovery`` (``after``, ``tolerance``: last time the error leaves
                   the tolerance, counted from ``after``)
``peak``           ``statistic`` = ``max`` | ``abs_max`` | ``rise`` (max minus the mean of
                   ``baseline``) | ``cycle_growth`` (slope of the per-``cycles`` maxima) |
                   ``peak_lag`` (time of the largest deviation of ``columns[1]`` minus that
                   of ``columns[0]`` from their ``baseline`` means) | ``error_at_peak_pct``
                   (``|output - reference| / reference`` at the largest deviation of
                   ``columns[0]``); ``columns`` (max over several columns)
``min``, ``mean``  of ``output`` in ``window``; ``mean`` with ``minus`` = another column
``slope``          least-squares slope of ``output`` over ``window`` [unit/s]
``steady_state``   plateaus of ``input`` (runs of a constant reference ≥ ``min_dwell``,
                   0.3 s), last ``settled_share`` (0.5) of each: ``statistic`` =
                   ``max_abs_error`` | ``max_rel_error_pct`` | ``max_mean`` |
                   ``variation`` (largest peak-to-peak, on plateaus ``above``/``below`` a level)
                   | ``p2p_ratio`` (peak-to-peak on plateau ``levels[0]`` over ``levels[1]``, or
                   in ``windows[0]`` over ``windows[1]``)
``oscillation``    ``field`` = ``frequency_hz`` | ``damping_ratio`` | ``decay_time_s``
                   (envelope time constant 1/(ζ ω_n)) of ``output`` in ``window``
``rig_parameter``  ``parameter`` (dotted rig key) or ``parameters`` (summed); ``from_unit``
                   converts a derived value, ``times`` multiplies it (e.g. a speed),
                   ``minus_parameter`` is subtracted (flow start = neutral − deadband)
``compare_reference``  ``reference`` (a CSV in ``reference_data/backhoe/traces/`` with its
                   provenance sidecar): peak of ``output`` over the reference's peak; a
                   missing, invalid or synthetic reference gives NaN with the reason
``emulation``      ``quantity`` = ``loop_gain_ratio`` | ``oil_column_frequency_hz`` |
                   ``reflected_inertia_kg_m2`` | ``motor_hose_frequency_hz`` |
                   ``moment_arm_m``: closed-form figures of the environment on the rig
                   (:mod:`hilqual.environments.feasibility`); ``at`` = a time at which the
                   backhoe's moment arm is read off the trace (default: its initial angle)
=================  ==========================================================================

Any kind also takes ``of = [a, b]`` with ``op = "ratio" | "difference"``: the metric is
computed from two metrics measured before it, no trace needed; and ``smooth`` (a time, e.g.
``"25 ms"``): ``output`` and ``columns`` are read through a centred moving average of that
length first.  The pressure sensors carry white noise of 0.25 % of 3000 psi (≈7.5 psi
standard deviation) plus the 24/75 Hz lines, more than a ±5 % band of a 200 psi step, so
settling, recovery and slow variation are read on the smoothed signal — as the thesis read
them off its plots — while spikes and noise shares use the raw samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from hilqual.catalogue.schema import Experiment, MetricSpec
from hilqual.errors import InputError, TraceError
from hilqual.metrics import (
    ChirpSchedule,
    chirp_metrics,
    effort_at_frequency,
    noise_share,
    oscillation_metrics,
    step_metrics,
)
from hilqual.qualify.figures import METRIC_UNITS
from hilqual.qualify.reference import BACKHOE_DATA, load_reference_trace
from hilqual.units import convert, parse_any_quantity

__all__ = ["Measurement", "measure", "measure_one", "metric_unit", "KIND_FUNCTIONS"]

NAN = float("nan")


@dataclass(frozen=True)
class Measurement:
    """One metric value in the unit of its name, with the reason when it is NaN."""

    value: float
    unit: str
    reason: str = ""

    def to_dict(self) -> dict:
        value = None if not math.isfinite(self.value) else float(self.value)
        out = {"value": value, "unit": self.unit}
        if self.reason:
            out["reason"] = self.reason
        return out


@dataclass(frozen=True)
class _Context:
    experiment: Experiment
    trace: pd.DataFrame
    rig: Any
    done: Mapping[str, Measurement]

    @property
    def t(self) -> np.ndarray:
        return self.trace["time_s"].to_numpy()

    def column(self, name: str | None) -> np.ndarray:
        if name is None:
            raise _Missing("the metric needs a trace column (input/output)")
        if name not in self.trace.columns:
            raise InputError(f"no trace column {name!r} (columns: docs/CONTRACTS.md)",
                             file=str(self.experiment.source), key="metrics.output")
        return self.trace[name].to_numpy()

    def mask(self, window) -> np.ndarray:
        t = self.t
        if window is None:
            return np.ones(t.size, bool)
        return (t >= window[0]) & (t <= window[1])

    @property
    def torque_limit(self) -> float:
        return self.rig["amplifier.torque_limit"]


class _Missing(Exception):
    """The metric cannot be measured from this trace (NaN with this reason)."""


def _seconds(value: Any) -> float:
    if isinstance(value, (int, float)):
        return float(value)
    return float(parse_any_quantity(value)[0])


def _si(value: Any) -> float:
    return float(parse_any_quantity(value)[0]) if isinstance(value, str) else float(value)


def _guard(opts: dict) -> float:
    """Time [s] a centred moving average (``smooth``) reaches ahead: plateaus and step
    windows end this much before the next reference change, so it does not leak in."""
    return 0.5 * _seconds(opts["smooth"]) + 0.001 if "smooth" in opts else 0.0


def _times(value: Any) -> list[float]:
    return [_seconds(v) for v in value] if isinstance(value, list) else [_seconds(value)]


# ---------------------------------------------------------------------------- kinds
def _step(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    field = opts.get("field", "settling_time_s")
    span = _seconds(opts.get("span", 1.5))
    band = float(opts.get("band", 0.02))
    t, u, y = ctx.t, ctx.column(spec.input), ctx.column(spec.output)
    values = []
    for t_step in _times(opts["t_step"]):
        later = np.flatnonzero((t > t_step) & (np.r_[False, np.diff(u) != 0]))
        end = min(t_step + span, t[later[0]] - _guard(opts) if later.size else math.inf)
        sel = (t >= t_step - 0.5) & (t < end)
        result = step_metrics(t[sel], y[sel], u=u[sel], t_step=t_step, band=band)
        value = getattr(result, field)
        if not np.isfinite(value):
            raise _Missing(result.reasons.get(field, f"{field} not measured") +
                           f" (step at {t_step:g} s)")
        values.append(value)
    return max(values, key=abs)


def _chirp_signal(ctx: _Context, column: str | None):
    if column is None:
        return None
    for key, spec in ctx.experiment.signals().items():
        port = key.split(".")[1] if key.startswith("ports.") else None
        if port and column.endswith(f"_{port}_rad_s") or port and column.endswith(f"_{port}_pa"):
            if getattr(spec, "kind", None) == "chirp":
                return spec
    return None


def _chirp(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    field = opts.get("field", spec.name)
    chirp = _chirp_signal(ctx, spec.input)
    options = {k: v for k, v in opts.items() if k not in ("field",)}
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
    return float(value)


def _effort(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    frequency = ctx.done[opts["at_metric"]].value
    if not np.isfinite(frequency):
        raise _Missing(f"{opts['at_metric']} was not measured")
    chirp = _chirp_signal(ctx, spec.input)
    if chirp is None:
        raise _Missing(f"input {spec.input!r} is not driven by a chirp")
    schedule = ChirpSchedule(chirp.f0, chirp.f1, chirp.start, chirp.stop - chirp.start,
                             "linear" if chirp.sweep == "linear" else "logarithmic")
    result = effort_at_frequency(ctx.t, ctx.column(spec.output), ctx.torque_limit, schedule,
                                 frequency, periods=float(opts.get("periods", 2.0)))
    return float(getattr(result, opts.get("field", "peak_share_pct")))


def _delay(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    t, y = ctx.t, ctx.column(spec.output)
    k0 = int(np.searchsorted(t, _seconds(opts["t_step"]) - 1e-9))
    changed = np.flatnonzero(y[k0:] != y[k0])
    if changed.size == 0:
        raise _Missing(f"{spec.output} never changes after the step")
    return float(t[k0 + changed[0]] - t[k0])


def _noise(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    full = _si(opts["full_scale"]) if "full_scale" in opts else ctx.torque_limit
    result = noise_share(ctx.t, ctx.column(spec.output), full, window=spec.window,
                         detrend=opts.get("detrend", "constant"))
    return float(result.share_pct)


def _tracking(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    statistic = opts.get("statistic", "rms")
    sel = ctx.mask(spec.window)
    t = ctx.t[sel]
    desired, achieved = ctx.column(spec.input)[sel], ctx.column(spec.output)[sel]
    error = achieved - desired
    if statistic == "peak":
        return float(np.max(np.abs(error)))
    if statistic == "rms":
        return float(np.sqrt(np.mean(error**2)))
    if statistic == "nrmse_pct":
        span = float(np.ptp(desired))
        if span <= 0:
            raise _Missing("the desired signal is constant: NRMSE undefined")
        return 100.0 * float(np.sqrt(np.mean(error**2))) / span
    if statistic == "relative_rms_pct":
        scale = float(np.sqrt(np.mean(desired**2)))
        if scale <= 0:
            raise _Missing("the desired signal is zero: relative RMS undefined")
        return 100.0 * float(np.sqrt(np.mean(error**2))) / scale
    if statistic == "recovery":
        after, tolerance = _seconds(opts["after"]), _si(opts["tolerance"])
        late = t >= after
        outside = np.flatnonzero(np.abs(error[late]) > tolerance)
        return 0.0 if outside.size == 0 else float(t[late][outside[-1]] - after)
    raise InputError(f"unknown tracking statistic {statistic!r}", key=f"metrics.{spec.name}")


def _deviation_peak(ctx: _Context, column: str, baseline, window) -> tuple[int, float]:
    y, t = ctx.column(column), ctx.t
    base = float(np.mean(y[ctx.mask(baseline)]))
    sel = np.flatnonzero(ctx.mask(window))
    k = sel[int(np.argmax(np.abs(y[sel] - base)))]
    return k, float(t[k])


def _peak(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    statistic = opts.get("statistic", "max")
    columns = opts.get("columns", [spec.output])
    sel = ctx.mask(spec.window)
    if statistic in ("max", "abs_max"):
        values = [ctx.column(c)[sel] for c in columns]
        return float(max((np.abs(v) if statistic == "abs_max" else v).max() for v in values))
    baseline = [_seconds(v) for v in opts.get("baseline", [0.0, 0.5])]
    if statistic == "rise":
        y = ctx.column(spec.output)
        return float(y[sel].max() - np.mean(y[ctx.mask(baseline)]))
    if statistic == "cycle_growth":
        peaks = [max(ctx.column(c)[ctx.mask([_seconds(a), _seconds(b)])].max() for c in columns)
                 for a, b in opts["cycles"]]
        return float(np.polyfit(np.arange(len(peaks)), peaks, 1)[0])
    if statistic == "peak_lag":
        _, t_first = _deviation_peak(ctx, columns[0], baseline, spec.window)
        _, t_second = _deviation_peak(ctx, columns[1], baseline, spec.window)
        return t_second - t_first
    if statistic == "error_at_peak_pct":
        k, _ = _deviation_peak(ctx, columns[0], baseline, spec.window)
        reference = _si(opts["reference"]) if "reference" in opts else ctx.column(spec.input)[k]
        return 100.0 * abs(ctx.column(spec.output)[k] - reference) / abs(reference)
    raise InputError(f"unknown peak statistic {statistic!r}", key=f"metrics.{spec.name}")


def _min(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    return float(ctx.column(spec.output)[ctx.mask(spec.window)].min())


def _mean(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    sel = ctx.mask(spec.window)
    y = ctx.column(spec.output)[sel]
    if "minus" in opts:
        y = y - ctx.column(opts["minus"])[sel]
    return float(np.mean(y))


def _slope(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    sel = ctx.mask(spec.window)
    return float(np.polyfit(ctx.t[sel], ctx.column(spec.output)[sel], 1)[0])


def _plateaus(ctx: _Context, spec: MetricSpec, opts: dict) -> list[tuple[float, np.ndarray]]:
    """(level, index array of the settled part) of each constant-reference run."""
    u = ctx.column(spec.input)
    dt = float(ctx.t[1] - ctx.t[0])
    min_len = int(_seconds(opts.get("min_dwell", 0.3)) / dt)
    share = float(opts.get("settled_share", 0.5))
    guard = int(math.ceil(_guard(opts) / dt))
    edges = np.flatnonzero(np.diff(u) != 0) + 1
    starts, stops = np.r_[0, edges], np.r_[edges - guard, u.size]
    runs = []
    for a, b in zip(starts, stops):
        if b - a >= min_len and (spec.window is None or spec.window[0] <= ctx.t[a] <= spec.window[1]):
            runs.append((float(u[a]), np.arange(b - int(share * (b - a)), b)))
    if not runs:
        raise _Missing("no plateau of the reference long enough")
    return runs


def _steady_state(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    statistic = opts.get("statistic", "max_abs_error")
    if "windows" in opts:
        y = ctx.column(spec.output)
        p2p = [float(np.ptp(y[ctx.mask([_seconds(a), _seconds(b)])])) for a, b in opts["windows"]]
        return p2p[0] / p2p[1]
    runs = _plateaus(ctx, spec, opts)
    y = ctx.column(spec.output)
    if statistic == "max_abs_error":
        return max(abs(float(np.mean(y[i])) - level) for level, i in runs)
    if statistic == "max_rel_error_pct":
        return max(100 * abs(float(np.mean(y[i])) - level) / abs(level) for level, i in runs if level)
    if statistic == "max_mean":
        return max(float(np.mean(y[i])) for _, i in runs)
    if statistic == "variation":
        above = _si(opts["above"]) if "above" in opts else -math.inf
        below = _si(opts["below"]) if "below" in opts else math.inf
        chosen = [float(np.ptp(y[i])) for level, i in runs if above < level <= below]
        if not chosen:
            raise _Missing("no plateau in the level range")
        return max(chosen)
    if statistic == "p2p_ratio":
        levels = [_si(v) for v in opts["levels"]]
        found = []
        for target in levels:
            match = [float(np.ptp(y[i])) for level, i in runs if math.isclose(level, target, rel_tol=1e-6)]
            if not match:
                raise _Missing(f"no plateau at {target:g}")
            found.append(match[0])
        return found[0] / found[1]
    raise InputError(f"unknown steady_state statistic {statistic!r}", key=f"metrics.{spec.name}")


def _oscillation(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    field = opts.get("field", "frequency_hz")
    kwargs = {k: float(v) for k, v in opts.items() if k in ("noise_sigmas", "min_amplitude")}
    result = oscillation_metrics(ctx.t, ctx.column(spec.output), window=spec.window, **kwargs)
    if field == "decay_time_s":
        wn, zeta = 2 * math.pi * result.natural_frequency_hz, result.damping_ratio
        value = 1.0 / (zeta * wn) if zeta > 0 and wn > 0 else NAN
        why = result.reasons.get("damping_ratio", "no decaying oscillation")
    else:
        value, why = getattr(result, field), result.reasons.get(field, "")
    if not np.isfinite(value):
        raise _Missing(why or f"{field}: no oscillation found")
    return float(value)


def _rig_parameter(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    keys = opts.get("parameters") or [opts["parameter"]]
    value = sum(ctx.rig[k] for k in keys) * float(opts.get("times", 1.0))
    if "minus_parameter" in opts:
        value -= ctx.rig[opts["minus_parameter"]]
    if "from_unit" in opts:
        return float(convert(value, opts["from_unit"], _pint_unit(metric_unit(spec.name))))
    return value


def _compare_reference(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    """Peak of ``output`` in ``window`` over the peak of the reference trace's column.

    The reference is read with its provenance (:func:`hilqual.qualify.reference.load_reference_trace`);
    a synthetic one, or one that fails validation, gives NaN with the reason.
    """
    name = str(opts.get("reference", ""))
    path = BACKHOE_DATA / "traces" / name
    if not path.is_file():
        raise _Missing(f"no measured or digitised reference {name} in "
                       "reference_data/backhoe/traces/ (a synthetic trace is refused for "
                       "fidelity verdicts)")
    try:
        reference = load_reference_trace(path)
    except TraceError as exc:
        raise _Missing(f"reference refused: {exc}") from None
    if reference.kind == "synthetic":
        raise _Missing(f"reference {name} is synthetic: refused for fidelity verdicts")
    # the sidecar's [compare] columns map reference columns to emulation columns
    mapped = [ref for ref, emulated in reference.columns.items() if emulated == spec.output]
    column = opts.get("reference_column", mapped[0] if mapped else spec.output)
    if column not in reference.frame.columns:
        raise _Missing(f"reference {name} has no column {column!r}")
    measured = float(ctx.column(spec.output)[ctx.mask(spec.window)].max())
    return measured / float(reference.frame[column].max())


def _emulation(spec: MetricSpec, ctx: _Context, opts: dict) -> float:
    """A closed-form figure of the experiment's environment on the rig
    (:func:`hilqual.environments.feasibility.emulation_figures`); ``at`` (a time) reads the
    backhoe's moment arm off the trace at that instant."""
    from hilqual.environments.dispatch import make_environment_on_rig
    from hilqual.environments.feasibility import EMULATION_QUANTITIES, emulation_figures

    quantity = opts["quantity"]
    if quantity not in EMULATION_QUANTITIES:
        raise InputError(f"unknown quantity {quantity!r} ({', '.join(EMULATION_QUANTITIES)})",
                         file=str(ctx.experiment.source), key=f"metrics.{spec.name}.options")
    spec_env = ctx.experiment.environment
    if spec_env is None:
        raise _Missing("the experiment has no [environment]")
    environment = make_environment_on_rig(spec_env.kind, spec_env.parameters, ctx.rig,
                                          file=ctx.experiment.source)
    arm = None
    if "at" in opts:
        index = int(np.searchsorted(ctx.t, _seconds(opts["at"])))
        arm = float(ctx.column("env_moment_arm_m")[min(index, ctx.t.size - 1)])
    figures = emulation_figures(environment, ctx.rig, moment_arm_m=arm)
    if quantity not in figures:
        raise _Missing(f"{quantity} does not apply to {spec_env.kind}")
    return figures[quantity]


KIND_FUNCTIONS: dict[str, Callable[[MetricSpec, _Context, dict], float]] = {
    "step": _step, "chirp": _chirp, "effort": _effort, "delay": _delay, "noise": _noise,
    "tracking": _tracking, "peak": _peak, "min": _min, "mean": _mean, "slope": _slope,
    "steady_state": _steady_state, "oscillation": _oscillation,
    "rig_parameter": _rig_parameter, "compare_reference": _compare_reference,
    "emulation": _emulation,
}

def metric_unit(name: str) -> str:
    """Unit of a metric from the *longest* matching name suffix.

    ``pressure_slope_rod_psi_s`` is psi/s, not s (the suffix table of figures.toml is
    matched longest first; ``hilqual.qualify.figures.metric_unit`` matches the shortest).
    """
    for suffix in sorted(METRIC_UNITS, key=len, reverse=True):
        if name.endswith("_" + suffix):
            return METRIC_UNITS[suffix]
    raise ValueError(f"metric name {name!r} has no unit suffix")


def _pint_unit(unit: str) -> str:
    return {"%": "percent", "1": "dimensionless"}.get(unit, unit)


def _si_unit(unit: str) -> str | None:
    """SI unit of the raw value for a metric unit, or None when no conversion is needed."""
    return {"psi": "Pa", "psi/s": "Pa/s", "normalized": "rad/s", "gpm": "m^3/s",
            "rpm": "rad/s", "in^3/rev": "m^3/rad", "degC": None, "kg*m^2": None,
            "m": None, "V": None}.get(unit)


def _derived(spec: MetricSpec, done: Mapping[str, Measurement], opts: dict) -> float:
    a, b = (done[name].value for name in opts["of"])
    op = opts.get("op", "ratio")
    if op == "ratio":
        return a / b if b else NAN
    if op == "difference":
        return a - b
    raise InputError(f"unknown op {op!r} (ratio, difference)", key=f"metrics.{spec.name}")


def _smoothed(trace: pd.DataFrame, spec: MetricSpec, opts: dict) -> pd.DataFrame:
    """A copy of ``trace`` whose output/columns pass a centred moving average (``smooth``)."""
    dt = float(trace["time_s"].iloc[1] - trace["time_s"].iloc[0])
    samples = max(1, int(round(_seconds(opts["smooth"]) / dt)))
    names = {c for c in [spec.output, *opts.get("columns", [])] if c in trace.columns}
    trace = trace.copy()
    for name in names:
        trace[name] = trace[name].rolling(samples, center=True, min_periods=1).mean()
    return trace


def measure_one(spec: MetricSpec, experiment: Experiment, trace: pd.DataFrame, rig,
                done: Mapping[str, Measurement]) -> Measurement:
    """One metric of ``trace``; a metric that cannot be measured is NaN with the reason."""
    opts = dict(spec.options)
    if "smooth" in opts:
        trace = _smoothed(trace, spec, opts)
    unit = metric_unit(spec.name)
    try:
        if "of" in opts:
            missing = [n for n in opts["of"] if not np.isfinite(done[n].value)]
            if missing:
                return Measurement(NAN, unit, f"{', '.join(missing)} not measured")
            value = _derived(spec, done, opts)
        else:
            ctx = _Context(experiment, trace, rig, done)
            value = KIND_FUNCTIONS[spec.kind](spec, ctx, opts)
            if spec.kind != "rig_parameter" and _si_unit(unit) is not None:
                value = float(convert(value, _si_unit(unit), _pint_unit(unit)))
    except _Missing as why:
        return Measurement(NAN, unit, str(why))
    except KeyError as exc:
        raise InputError(f"metric {spec.name!r} of kind {spec.kind!r} needs option {exc}",
                         file=str(experiment.source), key=f"metrics.{spec.name}.options") from None
    except TraceError as exc:
        return Measurement(NAN, unit, f"{spec.kind}: {exc}")
    except (ValueError, IndexError) as exc:
        if isinstance(exc, InputError):
            raise
        return Measurement(NAN, unit, f"{spec.kind}: {exc}")
    if not np.isfinite(value):
        return Measurement(NAN, unit, f"{spec.name} is not finite")
    return Measurement(float(value), unit)


def measure(experiment: Experiment, trace: pd.DataFrame, rig) -> dict[str, Measurement]:
    """Every ``[[metrics]]`` entry of ``experiment`` on ``trace``, in file order."""
    done: dict[str, Measurement] = {}
    for spec in experiment.metrics:
        done[spec.name] = measure_one(spec, experiment, trace, rig, done)
    return done

