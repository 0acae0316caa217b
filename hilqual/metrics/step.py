"""Step-response metrics from raw data, for steps from any level in either direction.

Unlike :func:`control.step_info`, which assumes a step from zero at ``t[0]``
(python-control issues #599, #550), the functions here estimate the initial
value from a window before the step and the final value from a window at the
end of the record, and measure every time from the step time ``t_step``.

Definitions (all on the normalised response ``r = (y - y0) / (y1 - y0)``, which
rises from 0 to 1 for steps up *and* down, so a step down gives the same times
as the mirrored step up):

- **initial value** ``y0``: mean of ``y`` over the pre-step window (samples
  with ``t < t_step``, the last ``initial_window_s`` of them if given); when
  there is no sample before the step, ``y[0]``.
- **final value** ``y1``: mean of ``y`` over the last ``final_window_s`` of the
  record (default: the last 5 % of the post-step record).
- **rise time**: from the first crossing of 10 % to the first crossing of 90 %
  (``rise_limits``), each interpolated linearly between samples.
- **settling time**: from ``t_step`` to the last exit from the band
  ``|r - 1| <= band`` (interpolated on the band edge).  nan when the response
  leaves the band inside the final-value window (it has not settled by the end
  of the record).
- **overshoot / undershoot** [%]: ``100 * (max r - 1)`` and ``100 * (-min r)``
  after the step, from the sample extremes (no inter-sample interpolation, as
  python-control), clipped at 0.
- **peak**: the sample extreme in the direction of the step, value in signal
  units, time from ``t_step`` (the first sample within ``PEAK_RTOL`` of the
  step from the extreme, so a flat top gives its start rather than a pick by
  rounding noise).
- **delay** (time to first detectable response): from ``t_step`` to the first
  time ``|y - y0|`` exceeds ``max(noise_sigmas * std_pre, delay_fraction * |y1 - y0|)``,
  where ``std_pre`` is the standard deviation over the pre-step window (0 when
  there is none), interpolated between samples.
- **steady-state error** [1]: ``(target1 - y1) / (target1 - target0)``, the
  remaining error as a fraction of the commanded step; needs the command ``u``.

Times are exact to within the linear interpolation between samples, so on a
smooth response they are well within one sample period; sampling may be
non-uniform.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hilqual.errors import TraceError
from hilqual.metrics.defaults import SETTLING_BAND
from hilqual.metrics._common import (
    SIGNAL_UNIT,
    MetricResult,
    first_crossing,
    interp_time,
    last_exit,
    metric,
)
from hilqual.metrics._validate import as_signal, as_time

__all__ = ["StepMetrics", "step_metrics", "detect_step_time", "SETTLING_BAND"]

#: default share of the post-step record averaged for the final value [1]
FINAL_WINDOW_SHARE = 0.05
#: samples within this fraction of the step from the extreme count as the peak [1]
PEAK_RTOL = 1e-9


@dataclass(frozen=True)
class StepMetrics(MetricResult):
    """Step-response metrics; see the module docstring for the definitions.

    Attributes
    ----------
    t_step_s : float
        Time of the step [s].
    initial_value, final_value : float
        Levels before and after the step [signal units].
    step_size : float
        ``final_value - initial_value`` [signal units]; negative for a step down.
    band : float
        Settling band as a fraction of ``|step_size|`` [1].
    rise_time_s, settling_time_s, delay_s, peak_time_s : float
        Times measured as defined above [s]; ``peak_time_s`` from ``t_step``.
    overshoot_pct, undershoot_pct : float
        Overshoot and undershoot [% of the step].
    peak_value : float
        Sample extreme in the step's direction [signal units].
    steady_state_error : float
        Remaining error as a fraction of the commanded step [1] (nan without ``u``).
    noise_std : float
        Standard deviation of ``y`` over the pre-step window [signal units].
    reasons : dict
        Metric name -> why that value is nan.
    """

    t_step_s: float
    initial_value: float
    final_value: float
    step_size: float
    band: float
    rise_time_s: float = metric("s")
    settling_time_s: float = metric("s")
    overshoot_pct: float = metric("%")
    undershoot_pct: float = metric("%")
    peak_value: float = metric(SIGNAL_UNIT)
    peak_time_s: float = metric("s")
    steady_state_error: float = metric("1")
    delay_s: float = metric("s")
    noise_std: float


def detect_step_time(t, u, *, name: str = "input") -> float:
    """Time [s] of the largest jump of a command ``u``: ``t[k]`` where ``u[k]`` is the new value.

    Raises
    ------
    TraceError
        The command never changes.
    """
    t = as_time(t)
    u = as_signal(u, t, name)
    du = np.abs(np.diff(u))
    if du.size == 0 or du.max() == 0:
        raise TraceError("is constant: there is no step to analyse", key=name)
    return float(t[int(np.argmax(du)) + 1])


def step_metrics(t, y, *, u=None, t_step: float | None = None,
                 band: float = SETTLING_BAND,
                 rise_limits: tuple[float, float] = (0.1, 0.9),
                 initial_window_s: float | None = None, final_window_s: float | None = None,
                 noise_sigmas: float = 5.0, delay_fraction: float = 0.01, unit: str = "",
                 name: str = "output", input_name: str = "input") -> StepMetrics:
    """Step-response metrics of ``y`` (optionally with its command ``u``).

    Parameters
    ----------
    t : array_like
        Time [s], strictly increasing (may be non-uniform).
    y : array_like
        Response [any unit].
    u : array_like, optional
        Command; gives ``t_step`` (its largest jump) when that is not given and
        the target levels for the steady-state error.
    t_step : float, optional
        Step time [s].  Default: from ``u``, else ``t[0]`` (a step from the
        first sample, as python-control assumes).
    band : float, default 0.02
        Settling band as a fraction of the step size [1] (the catalogue uses
        0.02 and 0.05).
    rise_limits : (float, float), default (0.1, 0.9)
        Rise-time levels as fractions of the step [1].
    initial_window_s, final_window_s : float, optional
        Lengths of the windows that give the initial and final values [s].
    noise_sigmas : float, default 5
        Delay threshold in pre-step standard deviations [1].
    delay_fraction : float, default 0.01
        Floor of the delay threshold as a fraction of the step [1].
    unit : str, optional
        Unit of ``y``, reported for ``peak_value`` by ``as_metrics``.
    name, input_name : str
        Column names for error messages.

    Returns
    -------
    StepMetrics
    """
    t = as_time(t)
    y = as_signal(y, t, name)
    _check_options(band, rise_limits)
    u, t_step = _command_and_step(t, u, t_step, input_name)
    post = t >= t_step
    if np.count_nonzero(post) < 3 or t_step > t[-1]:
        raise TraceError(f"step time {t_step:g} s leaves fewer than 3 samples after it", key=name)
    pre = _pre_mask(t, t_step, initial_window_s)
    fin = _final_mask(t, t_step, final_window_s)
    y0, noise = _level(y, pre)
    y1 = float(np.mean(y[fin]))
    reasons: dict[str, str] = {}
    sse = _steady_state_error(u, y1, pre, fin, reasons)
    values = _times(t[post], y[post], t_step, y0, y1, noise, fin[post], band, rise_limits,
                    noise_sigmas, delay_fraction, reasons)
    return StepMetrics(
        t_step_s=t_step, initial_value=y0, final_value=y1, step_size=y1 - y0, band=band,
        steady_state_error=sse, noise_std=noise, reasons=reasons, unit=unit, **values,
    )


def _command_and_step(t, u, t_step, input_name: str):
    """The checked command (or None) and the step time: given, the command's largest jump, or
    the first sample."""
    if u is not None:
        u = as_signal(u, t, input_name)
        if t_step is None:
            t_step = detect_step_time(t, u, name=input_name)
    return u, float(t[0]) if t_step is None else float(t_step)


def _check_options(band: float, rise_limits) -> None:
    if not 0.0 < band < 1.0:
        raise ValueError(f"band must be a fraction in (0, 1), got {band!r}")
    lo, hi = rise_limits
    if not 0.0 <= lo < hi <= 1.0:
        raise ValueError(f"rise_limits must satisfy 0 <= low < high <= 1, got {rise_limits!r}")


def _pre_mask(t, t_step, window_s):
    pre = t < t_step
    if window_s is not None:
        pre &= t >= t_step - window_s
    return pre


def _final_mask(t, t_step, window_s):
    if window_s is None:
        window_s = FINAL_WINDOW_SHARE * (t[-1] - t_step)
    fin = t >= t[-1] - window_s
    fin[-1] = True
    return fin


def _level(y, pre) -> tuple[float, float]:
    """Initial value and pre-step noise standard deviation."""
    n = np.count_nonzero(pre)
    if n == 0:
        return float(y[0]), 0.0
    noise = float(np.std(y[pre], ddof=1)) if n > 1 else 0.0
    return float(np.mean(y[pre])), noise


def _steady_state_error(u, y1, pre, fin, reasons) -> float:
    if u is None:
        reasons["steady_state_error"] = "no command given: the target level is unknown"
        return float("nan")
    u0 = float(np.mean(u[pre])) if np.any(pre) else float(u[0])
    u1 = float(np.mean(u[fin]))
    if u1 == u0:
        reasons["steady_state_error"] = "the command does not change between before and after"
        return float("nan")
    return (u1 - y1) / (u1 - u0)


def _times(t, y, t_step, y0, y1, noise, fin, band, rise_limits, noise_sigmas, delay_fraction,
           reasons) -> dict[str, float]:
    """Every time and amplitude metric of the post-step samples."""
    step = y1 - y0
    nan = float("nan")
    if step == 0 or abs(step) <= noise_sigmas * noise:
        why = f"no step: final - initial = {step:.3g} is within {noise_sigmas:g} noise std"
        for key in ("rise_time_s", "settling_time_s", "overshoot_pct", "undershoot_pct",
                    "peak_value", "peak_time_s", "delay_s"):
            reasons[key] = why
        return dict(rise_time_s=nan, settling_time_s=nan, overshoot_pct=nan, undershoot_pct=nan,
                    peak_value=nan, peak_time_s=nan, delay_s=nan)
    r = (y - y0) / step
    # first sample at the extreme, to rounding: a flat top gives its start
    k_peak = int(np.flatnonzero(r >= r.max() - PEAK_RTOL)[0])
    return dict(
        rise_time_s=_rise_time(t, r, rise_limits, reasons),
        settling_time_s=_settling_time(t, r, t_step, band, fin, reasons),
        overshoot_pct=100.0 * max(0.0, float(r[k_peak]) - 1.0),
        undershoot_pct=100.0 * max(0.0, -float(r.min())),
        peak_value=float(y[k_peak]),
        peak_time_s=float(t[k_peak]) - t_step,
        delay_s=_delay(t, r, t_step, max(noise_sigmas * noise / abs(step), delay_fraction),
                       reasons),
    )


def _rise_time(t, r, rise_limits, reasons) -> float:
    lo, hi = rise_limits
    t_lo, t_hi = first_crossing(t, r, lo), first_crossing(t, r, hi)
    if np.isnan(t_hi):  # a guard: the final value is a mean of samples, so max r >= 1
        reasons["rise_time_s"] = f"the response never reaches {100 * hi:g} % of the step"
    return t_hi - t_lo


def _settling_time(t, r, t_step, band, fin, reasons) -> float:
    t_in, k_out = last_exit(t, r, band)
    if np.isnan(t_in) or (k_out >= 0 and fin[k_out]):
        reasons["settling_time_s"] = (
            f"never settles: still outside the ±{100 * band:g} % band within the final window "
            f"that gives the final value (last exit at {t[k_out]:g} s)")
        return float("nan")
    return t_in - t_step


def _delay(t, r, t_step, threshold, reasons) -> float:
    dev = np.abs(r)
    above = np.flatnonzero(dev > threshold)
    if above.size == 0:  # cannot happen when the step exceeds the threshold; kept for safety
        reasons["delay_s"] = "the response never leaves the noise band"
        return float("nan")
    return interp_time(t, dev, int(above[0]), threshold) - t_step
