"""What every metric kind's function is given and may raise: the trace and the rig it came
from (:class:`Context`), a value with what goes beside it (:class:`Value`), the reason a value
cannot be measured (:class:`Missing`), and the time ranges a spec reads."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from hilqual.qualify.arrays import TraceArrays
from hilqual.qualify.rigview import RigView

__all__ = ["Context", "Missing", "Value", "Spec", "NAN", "STEP_LEAD_S", "REACHED_SMOOTH_S",
           "ENVIRONMENT_MEMO", "ARRAYS_MEMO", "pint_unit", "guard", "step_windows", "window",
           "step_reads", "steady_state_reads", "peak_reads"]

#: a metric spec (:class:`hilqual.catalogue.schema.MetricSpec`; not imported: the catalogue
#: reads the kinds' registry)
Spec = Any

NAN = float("nan")
#: time before a step that its analysis window starts [s]
STEP_LEAD_S = 0.5
#: centred moving average that gives "the highest pressure reached" on the settled parts of
#: the stairs (Q1's holdable stairs) [s]
REACHED_SMOOTH_S = 0.05
#: the memo key of the experiment's environment built on the rig (emulation metrics)
ENVIRONMENT_MEMO = "environment"
#: the memo key of the trace columns read as arrays: {id(trace): TraceArrays} (which keeps
#: the trace, so its id cannot name another frame while the memo lives)
ARRAYS_MEMO = "arrays"


def pint_unit(unit: str) -> str:
    """A metric name's unit as pint spells it (``%`` -> ``percent``, ``1`` -> dimensionless)."""
    return {"%": "percent", "1": "dimensionless"}.get(unit, unit)


class Missing(Exception):
    """The metric cannot be measured from this trace (NaN with this reason)."""


@dataclass(frozen=True)
class Value:
    """A kind's value with what goes beside it (a note, the metric function's result)."""

    value: float
    note: str = ""
    detail: Any = None


@dataclass(frozen=True)
class Context:
    experiment: Any   # the hilqual.catalogue.schema.Experiment
    trace: pd.DataFrame
    rig: RigView
    done: Mapping[str, Any]   # the metrics measured before (name -> Measurement)
    memo: dict = field(default_factory=dict)   # results shared by the metrics of one measure()

    @property
    def t(self) -> np.ndarray:
        return self.array("time_s")

    def column(self, name: str | None) -> np.ndarray:
        if name is None:
            raise Missing("the metric needs a trace column (input/output)")
        if name not in self.trace.columns:
            raise Missing(f"trace column {name!r} not provided by this rig")
        return self.array(name)

    def array(self, name: str) -> np.ndarray:
        """The trace column ``name`` as a contiguous read-only array, read from the frame once
        for every metric of one :func:`~hilqual.qualify.measure.measure`
        (:class:`~hilqual.qualify.arrays.TraceArrays`)."""
        traces = self.memo.setdefault(ARRAYS_MEMO, {})
        arrays = traces.get(id(self.trace))
        if arrays is None:
            arrays = traces[id(self.trace)] = TraceArrays(self.trace)
        return arrays[name]

    def mask(self, window) -> np.ndarray:
        t = self.t
        if window is None:
            return np.ones(t.size, bool)
        return (t >= window[0]) & (t <= window[1])

    def once(self, key, make: Callable[[], Any]) -> Any:
        """``make()``, made once for every metric of one measure() that asks ``key`` (a key
        naming a frame by its id: one read through :meth:`array`, which keeps it)."""
        if key not in self.memo:
            self.memo[key] = make()
        return self.memo[key]

    def window_times(self, window) -> tuple[np.ndarray, np.ndarray]:
        """(:meth:`mask` of ``window``, the times it selects), made once for every metric of
        one measure() that reads the window."""
        def make() -> tuple[np.ndarray, np.ndarray]:
            sel = self.mask(window)
            times = self.t[sel]
            times.flags.writeable = False  # shared by the metrics that read the window
            return sel, times

        return self.once(("window", id(self.trace), None if window is None else tuple(window)),
                         make)

    @property
    def torque_limit(self) -> float:
        if self.rig.torque_limit is None:
            raise Missing("the rig does not state its available torque")
        return self.rig.torque_limit


def guard(spec: Spec) -> float:
    """Time [s] a centred moving average (``smooth``) reaches ahead: plateaus and step
    windows end this much before the next reference change, so it does not leak in."""
    smooth = spec.typed_options.smooth
    return 0.5 * smooth + 0.001 if smooth is not None else 0.0


def step_windows(spec: Spec, t: np.ndarray, u: np.ndarray) -> list[tuple[float, float, float]]:
    """(t_step, start, end) of each step's analysis window: ``STEP_LEAD_S`` before it to
    ``span`` after it or the next change of the input (less the smoothing guard)."""
    opts = spec.typed_options
    out = []
    for t_step in opts.t_step:
        later = np.flatnonzero((t > t_step) & (np.r_[False, np.diff(u) != 0]))
        end = min(t_step + opts.span, t[later[0]] - guard(spec) if later.size else math.inf)
        out.append((t_step, t_step - STEP_LEAD_S, end))
    return out


def window(spec: Spec, ctx: Context) -> list[tuple[float, float]]:
    return [spec.window or (-math.inf, math.inf)]


def step_reads(spec: Spec, ctx: Context) -> list[tuple[float, float]]:
    if spec.input not in ctx.trace.columns:
        return window(spec, ctx)
    return [(a, b) for _, a, b in step_windows(spec, ctx.t, ctx.column(spec.input))]


def steady_state_reads(spec: Spec, ctx: Context) -> list[tuple[float, float]]:
    windows = spec.typed_options.windows
    return list(windows) if windows is not None else window(spec, ctx)


def peak_reads(spec: Spec, ctx: Context) -> list[tuple[float, float]]:
    opts = spec.typed_options
    if opts.statistic == "cycle_growth":
        return list(opts.cycles)
    if opts.statistic in ("rise", "peak_lag", "error_at_peak_pct"):
        return [*window(spec, ctx), opts.baseline]
    return window(spec, ctx)
