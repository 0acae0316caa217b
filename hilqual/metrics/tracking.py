"""Tracking error, and comparison of a trace with a reference trace.

- :func:`tracking_error`: RMS and peak of ``achieved - desired`` on one time base.
- :func:`compare_traces`: both traces are linearly resampled onto a common,
  uniform time base over the interval they share (sample period: the coarser
  of the two median periods, or ``dt``); the test trace is then aligned on the
  reference by the cross-correlation peak within ``±max_shift_s`` (refined
  between samples by a parabola through the peak), and NRMSE, correlation and
  RMS / peak error are computed on the overlap.  ``shift_s > 0`` means the test
  lags the reference: ``test(t) ≈ ref(t - shift_s)``.
- :func:`funnel_check`: a tolerance funnel in the manner of LBNL's *funnel* /
  ``pyfunnel``: around each reference point a rectangle of half-width
  ``atol_t`` and half-height ``max(atol_y, rtol_y * range(ref))``; the funnel is
  the envelope of the rectangles, and a test point fails when it lies outside.
  ``pyfunnel`` itself is not used: it writes CSV files to a directory, prints,
  asserts, and converts the arrays to Python lists (slow at 1 kHz), while a
  metric must return values in memory.

NRMSE is the RMS error over the reference's range ``max(ref) - min(ref)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hilqual.errors import TraceError
from hilqual.metrics._common import SIGNAL_UNIT, MetricResult, metric
from hilqual.metrics._validate import as_signal, as_time, sample_period, uniform, window_mask

__all__ = [
    "TrackingMetrics",
    "ComparisonMetrics",
    "FunnelResult",
    "tracking_error",
    "recovery_time",
    "common_time_base",
    "estimate_shift",
    "compare_traces",
    "funnel_check",
]


@dataclass(frozen=True)
class TrackingMetrics(MetricResult):
    """Error ``achieved - desired``.

    Attributes
    ----------
    rms_error, peak_error, mean_error : float
        RMS, largest absolute and mean error [signal units].
    peak_error_time_s : float
        Time of the largest absolute error [s].
    nrmse_pct : float
        RMS error over the desired signal's range ``max - min`` [%] (nan for a constant
        desired signal).
    relative_rms_pct : float
        RMS error over the desired signal's RMS [%] (nan for a zero desired signal).
    """

    rms_error: float = metric(SIGNAL_UNIT, "tracking_rms_error")
    peak_error: float = metric(SIGNAL_UNIT, "tracking_peak_error")
    mean_error: float
    peak_error_time_s: float
    nrmse_pct: float = float("nan")
    relative_rms_pct: float = float("nan")


def tracking_error(t, desired, achieved, *, window=None, unit: str = "",
                   desired_name: str = "desired", achieved_name: str = "achieved"
                   ) -> TrackingMetrics:
    """RMS, peak and mean of ``achieved - desired`` over a window.

    Parameters
    ----------
    t : array_like
        Time [s].
    desired, achieved : array_like
        Reference and response [same unit].
    window : (float or None, float or None), optional
        ``(start_s, end_s)``; default the whole record.
    unit : str, optional
        Unit of the signals, reported by ``as_metrics``.
    """
    t = as_time(t)
    d = as_signal(desired, t, desired_name)
    a = as_signal(achieved, t, achieved_name)
    sel = window_mask(t, window)
    err = a[sel] - d[sel]
    k = int(np.argmax(np.abs(err)))
    rms = float(np.sqrt(np.mean(err**2)))
    span, scale = float(np.ptp(d[sel])), float(np.sqrt(np.mean(d[sel] ** 2)))
    reasons = {}
    if span <= 0:
        reasons["nrmse_pct"] = "the desired signal is constant: NRMSE undefined"
    if scale <= 0:
        reasons["relative_rms_pct"] = "the desired signal is zero: relative RMS undefined"
    return TrackingMetrics(
        rms_error=rms, peak_error=float(abs(err[k])),
        mean_error=float(err.mean()), peak_error_time_s=float(t[sel][k]),
        nrmse_pct=100.0 * rms / span if span > 0 else float("nan"),
        relative_rms_pct=100.0 * rms / scale if scale > 0 else float("nan"),
        reasons=reasons, unit=unit)


def recovery_time(t, desired, achieved, *, after: float, tolerance: float,
                  desired_name: str = "desired", achieved_name: str = "achieved") -> float:
    """Time from ``after`` to the last sample whose error exceeds ``tolerance`` [s].

    0 when the error stays within ``tolerance`` from ``after`` on (thesis Fig. 25: how long a
    flow disturbance moves the pressure).

    Parameters
    ----------
    t : array_like  [s]
    desired, achieved : array_like  [same unit]
    after : float  [s]
    tolerance : float  [signal unit], > 0
    """
    t = as_time(t)
    err = as_signal(achieved, t, achieved_name) - as_signal(desired, t, desired_name)
    late = t >= after
    outside = np.flatnonzero(np.abs(err[late]) > tolerance)
    return 0.0 if outside.size == 0 else float(t[late][outside[-1]] - after)


def common_time_base(t_ref, y_ref, t_test, y_test, *, dt: float | None = None,
                     ref_name: str = "reference", test_name: str = "test"):
    """Resample two traces onto a uniform time base over their shared interval.

    Returns ``(t, ref, test)``.  The period is ``dt`` [s] or the coarser median period.

    Raises
    ------
    TraceError
        The traces share fewer than 2 samples' worth of time.
    """
    t_ref, t_test = as_time(t_ref, f"{ref_name} time"), as_time(t_test, f"{test_name} time")
    y_ref = as_signal(y_ref, t_ref, ref_name)
    y_test = as_signal(y_test, t_test, test_name)
    step = dt or max(sample_period(t_ref), sample_period(t_test))
    start, end = max(t_ref[0], t_test[0]), min(t_ref[-1], t_test[-1])
    if end - start < step:
        raise TraceError(
            f"shares only [{start:g}, {end:g}] s with the reference: too short to compare",
            key=test_name)
    t = start + step * np.arange(int(np.floor((end - start) / step + 1e-9)) + 1)
    return t, np.interp(t, t_ref, y_ref), np.interp(t, t_test, y_test)


def estimate_shift(t, ref, test, max_shift_s: float) -> tuple[float, bool]:
    """Delay [s] of ``test`` behind ``ref`` (uniform ``t``) from the cross-correlation peak.

    Lags are limited to ``±max_shift_s``; at each lag the Pearson correlation
    coefficient of the two overlapping parts is used, so short overlaps are not
    favoured.  Returns ``(shift_s, at_bound)``, ``at_bound`` True when the peak
    is on the limit (the true shift may be larger).
    """
    dt = float(t[1] - t[0])
    r, s = ref - ref.mean(), test - test.mean()  # better conditioned sums
    import scipy.signal  # here: importing it costs a process about a second

    full = scipy.signal.correlate(s, r, mode="full", method="fft")
    lags = scipy.signal.correlation_lags(s.size, r.size, mode="full")
    k_max = min(int(np.floor(max_shift_s / dt + 1e-9)), s.size - 2)
    sel = np.abs(lags) <= k_max
    lags = lags[sel]
    n = s.size - np.abs(lags)
    sum_r, sq_r = _overlap_sums(r, -lags)
    sum_s, sq_s = _overlap_sums(s, lags)
    cov = full[sel] - sum_r * sum_s / n
    var = np.maximum((sq_r - sum_r**2 / n) * (sq_s - sum_s**2 / n), np.finfo(float).tiny)
    c = cov / np.sqrt(var)
    i = int(np.argmax(c))
    at_bound = i in (0, c.size - 1) and k_max > 0
    frac = 0.0
    if 0 < i < c.size - 1:
        den = c[i - 1] - 2 * c[i] + c[i + 1]
        frac = 0.5 * (c[i - 1] - c[i + 1]) / den if den < 0 else 0.0
    return float((lags[i] + frac) * dt), bool(at_bound)


def _overlap_sums(x: np.ndarray, lags: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sum and sum of squares of the part of ``x`` paired at each lag:
    ``x[k:]`` for k >= 0, ``x[:n+k]`` for k < 0."""
    out = []
    for values in (x, x**2):
        head = np.concatenate([[0.0], np.cumsum(values)])
        out.append(np.where(lags >= 0, head[-1] - head[np.clip(lags, 0, None)],
                            head[x.size + np.clip(lags, None, 0)]))
    return out[0], out[1]


@dataclass(frozen=True, eq=False)
class FunnelResult(MetricResult):
    """Outcome of a tolerance-funnel check.

    Attributes
    ----------
    passed : bool
        Every test point inside the funnel.
    n_outside : int
        Test points outside.
    outside_pct : float
        Share of the checked test points outside [%].
    max_excess : float
        Largest distance of a test point outside the funnel [signal units] (0 if none).
    first_outside_s : float
        Time of the first test point outside [s] (nan if none).
    t, lower, upper : ndarray
        The funnel on the reference's (uniform) time base [s], [signal units].
    """

    passed: bool
    n_outside: int
    outside_pct: float = metric("%", "funnel_outside_pct")
    max_excess: float = metric(SIGNAL_UNIT, "funnel_max_excess")
    first_outside_s: float
    t: np.ndarray = field(repr=False)
    lower: np.ndarray = field(repr=False)
    upper: np.ndarray = field(repr=False)


def funnel_check(t_ref, y_ref, t_test, y_test, *, atol_t: float = 0.0, atol_y: float = 0.0,
                 rtol_y: float = 0.0, unit: str = "", ref_name: str = "reference",
                 test_name: str = "test") -> FunnelResult:
    """Check a test trace against a tolerance funnel around a reference trace.

    Parameters
    ----------
    t_ref, y_ref : array_like
        Reference time [s] and values [signal units].
    t_test, y_test : array_like
        Test time [s] and values; points outside the reference's time span are not checked.
    atol_t : float, default 0
        Half-width of the tolerance in time [s] (rounded to whole reference samples).
    atol_y, rtol_y : float, default 0
        Half-height: ``max(atol_y, rtol_y * (max(y_ref) - min(y_ref)))`` [signal units].
    """
    from hilqual import citations

    citations.register("LBNLFunnel")
    if min(atol_t, atol_y, rtol_y) < 0:
        raise ValueError("funnel tolerances must be >= 0")
    t_r = as_time(t_ref, f"{ref_name} time")
    y_r = as_signal(y_ref, t_r, ref_name)
    t_x = as_time(t_test, f"{test_name} time")
    y_x = as_signal(y_test, t_x, test_name)
    t_r, y_r = uniform(t_r, y_r)
    half = max(atol_y, rtol_y * float(np.ptp(y_r)))
    size = 2 * int(round(atol_t / sample_period(t_r))) + 1
    import scipy.ndimage

    upper = scipy.ndimage.maximum_filter1d(y_r, size, mode="nearest") + half
    lower = scipy.ndimage.minimum_filter1d(y_r, size, mode="nearest") - half
    inside_span = (t_x >= t_r[0]) & (t_x <= t_r[-1])
    tx, yx = t_x[inside_span], y_x[inside_span]
    excess = np.maximum(yx - np.interp(tx, t_r, upper), np.interp(tx, t_r, lower) - yx)
    out = excess > 0
    n_out = int(np.count_nonzero(out))
    return FunnelResult(
        passed=n_out == 0, n_outside=n_out, outside_pct=100.0 * n_out / max(tx.size, 1),
        max_excess=float(max(excess.max(initial=0.0), 0.0)),
        first_outside_s=float(tx[out][0]) if n_out else float("nan"),
        t=t_r, lower=lower, upper=upper, unit=unit)


@dataclass(frozen=True)
class ComparisonMetrics(MetricResult):
    """A test trace against a reference trace after alignment.

    Attributes
    ----------
    shift_s : float
        Delay of the test behind the reference removed before comparing [s].
    shift_at_bound : bool
        The correlation peak lies on ``±max_shift_s`` (the shift may be larger).
    nrmse : float
        RMS error over the reference's range [1].
    correlation : float
        Pearson correlation coefficient [1].
    rms_error, peak_error : float
        [signal units].
    n_samples : int
        Samples compared on the common time base.
    funnel : FunnelResult or None
        The funnel check, when tolerances were given.
    """

    shift_s: float = metric("s", "time_shift_s")
    shift_at_bound: bool
    nrmse: float = metric("1")
    correlation: float = metric("1")
    rms_error: float = metric(SIGNAL_UNIT)
    peak_error: float = metric(SIGNAL_UNIT)
    n_samples: int
    funnel: FunnelResult | None = None

    def as_metrics(self, prefix: str = "") -> dict[str, tuple[float, str]]:
        """The comparison metrics, plus the funnel's when there is one."""
        out = super().as_metrics(prefix)
        if self.funnel is not None:
            out.update(self.funnel.as_metrics(prefix))
        return out


def compare_traces(t_ref, y_ref, t_test, y_test, *, max_shift_s: float = 0.1,
                   align: bool = True, dt: float | None = None, funnel: dict | None = None,
                   unit: str = "", ref_name: str = "reference", test_name: str = "test"
                   ) -> ComparisonMetrics:
    """Compare a test trace with a reference trace (see the module docstring).

    Parameters
    ----------
    t_ref, y_ref, t_test, y_test : array_like
        Times [s] and values [same unit] of both traces.
    max_shift_s : float, default 0.1
        Largest time shift searched when aligning [s].
    align : bool, default True
        Align by cross-correlation; False compares as recorded.
    dt : float, optional
        Period of the common time base [s].
    funnel : dict, optional
        Keyword arguments of :func:`funnel_check` (``atol_t``, ``atol_y``,
        ``rtol_y``), applied to the aligned test trace.
    """
    t, ref, test = common_time_base(t_ref, y_ref, t_test, y_test, dt=dt, ref_name=ref_name,
                                    test_name=test_name)
    shift, at_bound = estimate_shift(t, ref, test, max_shift_s) if align else (0.0, False)
    keep = (t + shift >= t[0]) & (t + shift <= t[-1])
    if np.count_nonzero(keep) < 2:
        raise TraceError("too short to compare after alignment", key=test_name)
    t, ref = t[keep], ref[keep]
    # the original test samples, read at t + shift (checked by common_time_base)
    test = np.interp(t + shift, np.asarray(t_test, dtype=float), np.asarray(y_test, dtype=float))
    err = test - ref
    reasons: dict[str, str] = {}
    rng = float(np.ptp(ref))
    nrmse = float(np.sqrt(np.mean(err**2)) / rng) if rng > 0 else float("nan")
    if rng == 0:
        reasons["nrmse"] = "the reference is constant: its range is 0"
    corr = _correlation(ref, test, reasons)
    fun = None
    if funnel is not None:
        fun = funnel_check(t, ref, t, test, unit=unit, **funnel)
    return ComparisonMetrics(shift, at_bound, nrmse, corr, float(np.sqrt(np.mean(err**2))),
                             float(np.max(np.abs(err))), int(t.size), fun, reasons=reasons,
                             unit=unit)


def _correlation(a: np.ndarray, b: np.ndarray, reasons: dict) -> float:
    if np.ptp(a) == 0 or np.ptp(b) == 0:
        reasons["correlation"] = "a constant trace has no correlation"
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])
