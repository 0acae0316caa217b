"""An experiment's ``[[metrics]]`` computed from its trace: specs mapped to metric calls.

Every value is computed by :mod:`hilqual.metrics`; each metric kind's function
(:data:`hilqual.qualify.kinds.METRIC_KINDS`) picks the trace columns and the window a spec
names and reads its typed options (validated when the catalogue loaded).  This module walks
the specs in file order (:func:`measure`; a metric may use one measured before it:
``options.at_metric``, ``options.of``), refuses a clipped reading, and converts the SI result
into the unit of the metric name's suffix (``_psi``, ``_hz``, ``_normalized`` ...).  A value
that cannot be measured is NaN with the reason (its criterion becomes an ``error``):

- a column the rig does not provide: "not provided by this rig";
- a pressure sensor at its full scale anywhere the metric reads: "clipped at 3000 psi full
  scale for N samples" -- a clipped reading bounds the true value from below only, so no
  band can be judged on it (``Measurement.clipped``);
- the metric is not defined on the record (no step, no oscillation, ...): its reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
import pandas as pd

from hilqual.errors import TraceError
from hilqual.metrics import levels
from hilqual.metrics.health import full_scale_samples
from hilqual.metrics.levels import MetricUndefined
from hilqual.qualify.arrays import TraceArrays
from hilqual.qualify.kinds import METRIC_KINDS
from hilqual.qualify.kinds.context import (ARRAYS_MEMO, ENVIRONMENT_MEMO, NAN, Context, Missing,
                                           Value, pint_unit)
from hilqual.qualify.rigview import RigView
from hilqual.units import convert, metric_si_unit, metric_unit, pa_to_psi

if TYPE_CHECKING:  # the catalogue's schema: its types only (the catalogue reads this layer)
    from hilqual.catalogue.schema import Experiment, MetricSpec

__all__ = ["Measurement", "measure", "measure_one"]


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




def _at_full_scale(ctx: Context, column: str) -> np.ndarray | None:
    """Indices of the samples at which ``column`` reads its full scale (None: never), found
    once for every metric of one :func:`measure` (the memo keeps the frame its id names:
    :meth:`Context.array`)."""
    def make() -> np.ndarray | None:
        scale, tolerance = ctx.rig.full_scale[column]
        at = np.flatnonzero(full_scale_samples(ctx.array(column), full_scale=scale,
                                               tolerance=tolerance))
        return at if at.size else None

    return ctx.once(("at full scale", id(ctx.trace), column), make)


def _clipping(spec: MetricSpec, ctx: Context) -> str | None:
    """Why the metric reads a clipped sensor, or None."""
    for column in spec.columns():
        if column not in ctx.rig.full_scale or column not in ctx.trace.columns:
            continue
        at = _at_full_scale(ctx, column)
        if at is None:  # the sensor never reads its full scale: nothing the metric reads is
            continue
        t = ctx.t[at]
        read = np.zeros(t.size, dtype=bool)
        for a, b in METRIC_KINDS[spec.kind].reads(spec, ctx):
            read |= (t >= a) & (t <= b)
        n = int(read.sum())
        if n:
            scale = ctx.rig.full_scale[column][0]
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
        ctx = Context(experiment, trace, rig, done, memo)
        clipped = _clipping(spec, ctx)
        if clipped is not None:
            return Measurement(NAN, unit, clipped, clipped=True)
        if opts.smooth is not None:
            ctx = Context(experiment, _smoothed(trace, spec), rig, done, memo)
        try:
            value = METRIC_KINDS[spec.kind].measure(spec, ctx)
        except (Missing, MetricUndefined) as why:
            return Measurement(NAN, unit, str(why))
        except (TraceError, ValueError, IndexError) as exc:
            return Measurement(NAN, unit, f"{spec.kind}: {exc}")
        value, note, detail = ((value.value, value.note, value.detail)
                               if isinstance(value, Value) else (value, "", None))
        si = metric_si_unit(unit)
        if METRIC_KINDS[spec.kind].converts and si is not None:
            value = float(convert(value, si, pint_unit(unit)))
    if not np.isfinite(value):
        return Measurement(NAN, unit, f"{spec.name} is not finite")
    return Measurement(float(value), unit, note=note, detail=detail)


def measure(experiment: Experiment, trace: pd.DataFrame, rig: RigView, *,
            environment=None, arrays: TraceArrays | None = None) -> dict[str, Measurement]:
    """Every ``[[metrics]]`` entry of ``experiment`` on ``trace``, in file order.

    Parameters
    ----------
    experiment : hilqual.catalogue.schema.Experiment
    trace : pandas.DataFrame  a 1 kHz trace in SI (docs/CONTRACTS.md), simulated or recorded
    rig : RigView  what the qualification knows of the rig (:func:`hilqual.adapters.rig_view`)
    environment : optional
        The experiment's environment built on ``rig.rig`` (the one the run's scenario held),
        so the ``emulation`` metrics need not build it again.
    arrays : TraceArrays, optional
        ``trace``'s columns as arrays, shared with the run's other readers (H1's checks:
        :func:`hilqual.qualify.health.experiment_health`); default: read here.

    Returns
    -------
    dict of str to Measurement  by metric name, each in the unit of its name (NaN with the
    reason when it cannot be measured)

    Examples
    --------
    S3's speed step measured on a trace of the twin:

    >>> from hilqual.adapters import TwinAdapter, rig_view
    >>> from hilqual.catalogue.loader import load_experiment
    >>> from hilqual.catalogue.scenario import build_scenario
    >>> from hilqual.paths import DEFAULT_CATALOGUE
    >>> from hilqual.rig import load_rig, simulate
    >>> s3 = load_experiment(DEFAULT_CATALOGUE / "S3-speed-step.toml")
    >>> rig = load_rig()
    >>> trace = simulate(rig, build_scenario(s3, rig), seed=0)
    >>> metrics = measure(s3, trace, rig_view(TwinAdapter(rig)))
    >>> round(metrics["delay_s"].value, 6), metrics["delay_s"].unit  # Fig. 37's 9 ms (S4)
    (0.009, 's')
    """
    done: dict[str, Measurement] = {}
    memo: dict = {} if environment is None else {ENVIRONMENT_MEMO: environment}
    if arrays is not None and arrays.trace is trace:
        memo[ARRAYS_MEMO] = {id(trace): arrays}
    for spec in experiment.metrics:
        done[spec.name] = measure_one(spec, experiment, trace, rig, done, memo)
    return done
