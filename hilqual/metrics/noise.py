"""Noise of a signal in steady state as a share of a full scale.

- :func:`noise_share` (thesis: torque noise): ``share = 100 * std(y - trend) / full_scale``
  over a steady window, where the trend is the window's mean (``detrend="constant"``,
  default), its least-squares line (``"linear"``, for a slowly drifting operating point).
  The standard deviation uses ``ddof=1`` (``ddof=2`` after a linear trend).
- :func:`sensor_noise` (thesis p. 33-34, Fig. 16: a sensor's noise "less than 1% of maximum
  signal level", its DFT with spikes at 24 and 75 Hz): the peak-to-peak of a reading over a
  steady window after its least-squares line, as a share of the sensor's full scale, and the
  frequencies of the reading's two strongest spectral lines.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hilqual.metrics._common import MetricResult, SIGNAL_UNIT, metric
from hilqual.metrics._validate import as_signal, as_time, window_mask

__all__ = ["NoiseMetrics", "noise_share", "SensorNoiseMetrics", "sensor_noise",
           "detrended_peak_to_peak"]

_DETRENDS = ("constant", "linear")


@dataclass(frozen=True)
class NoiseMetrics(MetricResult):
    """Noise over a steady window.

    Attributes
    ----------
    std : float
        Standard deviation about the trend [signal units].
    share_pct : float
        ``100 * std / full_scale`` [%].
    mean : float
        Mean over the window [signal units].
    n_samples : int
        Samples in the window.
    window_s : (float, float)
        First and last time of the window [s].
    """

    std: float
    share_pct: float = metric("%", "noise_share_pct")
    mean: float
    n_samples: int
    window_s: tuple[float, float]


def noise_share(t, y, full_scale: float, *, window=None, detrend: str = "constant",
                name: str = "signal") -> NoiseMetrics:
    """Standard deviation of ``y`` over a steady window as a share of ``full_scale``.

    Parameters
    ----------
    t, y : array_like
        Time [s] and signal, e.g. torque command [N·m].
    full_scale : float
        Reference magnitude, e.g. the available torque [same unit], > 0.
    window : (float or None, float or None), optional
        Steady window ``(start_s, end_s)``; default the whole record.
    detrend : {"constant", "linear"}, default "constant"
        Trend removed before the standard deviation.

    Returns
    -------
    NoiseMetrics
        ``as_metrics(prefix="torque_")`` gives ``torque_noise_share_pct``.
    """
    if not full_scale > 0:
        raise ValueError(f"full_scale must be positive, got {full_scale!r}")
    if detrend not in _DETRENDS:
        raise ValueError(f"detrend must be one of {_DETRENDS}, got {detrend!r}")
    t = as_time(t)
    y = as_signal(y, t, name)
    sel = window_mask(t, window)
    ts, ys = t[sel], y[sel]
    if detrend == "linear" and ys.size > 2:
        resid = ys - np.polyval(np.polyfit(ts - ts[0], ys, 1), ts - ts[0])
        std = float(np.sqrt(np.sum(resid**2) / (resid.size - 2)))
    else:
        std = float(np.std(ys, ddof=1))
    return NoiseMetrics(std, 100.0 * std / full_scale, float(ys.mean()), int(ys.size),
                        (float(ts[0]), float(ts[-1])))


def detrended_peak_to_peak(t, y) -> float:
    """Peak-to-peak of ``y`` after removing its least-squares line in ``t`` [unit of y]
    (0 for fewer than 3 samples): a drift of the operating point is no noise."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if y.size < 3:
        return 0.0
    tc = t - t.mean()
    slope = float(np.dot(tc, y - y.mean()) / np.dot(tc, tc))
    residual = y - slope * tc
    return float(residual.max() - residual.min())


@dataclass(frozen=True)
class SensorNoiseMetrics(MetricResult):
    """A sensor's reading over a steady window (:func:`sensor_noise`).

    Attributes
    ----------
    peak_to_peak : float
        Peak-to-peak after the window's least-squares line [signal units].
    share_fs_pct : float
        ``100 * peak_to_peak / full_scale`` [%].
    line_low_hz, line_high_hz : float
        The lower and the higher frequency of the two strongest spectral lines at or above
        ``min_line_hz`` [Hz] (nan when the spectrum has fewer than two peaks there).
    n_samples : int
    window_s : (float, float)
    """

    peak_to_peak: float = metric(SIGNAL_UNIT)
    share_fs_pct: float = metric("%", "noise_share_fs_pct")
    line_low_hz: float = metric("Hz")
    line_high_hz: float = metric("Hz")
    n_samples: int = 0
    window_s: tuple[float, float] = (float("nan"), float("nan"))


#: a spectral line is at most this many Welch bins wide at half its prominence (a loop's
#: resonance is broader); it is ranked by its height over the median of the bins around it
LINE_MAX_WIDTH_BINS = 3
LINE_FLOOR_BINS = 10


def _strongest_lines(t: np.ndarray, y: np.ndarray, min_hz: float, count: int) -> list[float]:
    """Frequencies [Hz] of the ``count`` spikes at or above ``min_hz`` of the Welch power
    spectrum of ``y`` (Hann segments of about 1 s, half overlapping) that stand highest above
    their neighbourhood: narrow peaks (:data:`LINE_MAX_WIDTH_BINS`), each ranked by its power
    over the median power of the :data:`LINE_FLOOR_BINS` bins on either side."""
    from scipy.signal import find_peaks, welch

    fs = 1.0 / float(np.median(np.diff(t)))
    segment = min(y.size, int(2 ** np.round(np.log2(fs))))
    frequency, power = welch(y - y.mean(), fs=fs, nperseg=segment)
    peaks, _ = find_peaks(power, prominence=0.0, width=(None, LINE_MAX_WIDTH_BINS),
                          rel_height=0.5)
    peaks = peaks[frequency[peaks] >= min_hz]
    height = []
    for k in peaks:
        around = np.r_[power[max(k - LINE_FLOOR_BINS, 0):max(k - 1, 0)],
                       power[k + 2:k + 1 + LINE_FLOOR_BINS]]
        floor = float(np.median(around)) if around.size else 0.0
        height.append(power[k] / floor if floor > 0 else np.inf)
    order = np.argsort(height)[::-1][:count]
    return sorted(float(frequency[peaks[i]]) for i in order)


def sensor_noise(t, y, full_scale: float, *, window=None, min_line_hz: float = 10.0,
                 name: str = "signal") -> SensorNoiseMetrics:
    """A sensor's noise at a steady hold: its peak-to-peak share of full scale and its lines.

    Parameters
    ----------
    t, y : array_like
        Time [s] and the sensor's reading, e.g. a pressure [Pa].
    full_scale : float
        The sensor's full-scale reading [unit of y], > 0 (3000 psi, thesis p. 33).
    window : (float or None, float or None), optional
        The steady window ``(start_s, end_s)``; default the whole record.
    min_line_hz : float, default 10
        Spectral lines are looked for at or above this frequency [Hz]: below it lie a
        pressure loop's own slow motions, not the sensor's lines.

    Returns
    -------
    SensorNoiseMetrics
        ``share_fs_pct`` is thesis Fig. 16's "less than 1% of maximum signal level" read as a
        peak-to-peak; ``line_low_hz`` / ``line_high_hz`` its "spikes at 24 and 75 Hz".
    """
    if not full_scale > 0:
        raise ValueError(f"full_scale must be positive, got {full_scale!r}")
    t = as_time(t)
    y = as_signal(y, t, name)
    sel = window_mask(t, window)
    ts, ys = t[sel], y[sel]
    spread = detrended_peak_to_peak(ts, ys)
    lines = _strongest_lines(ts, ys, min_line_hz, 2) if ys.size >= 16 else []
    low, high = (lines + [float("nan")] * 2)[:2] if len(lines) == 2 else (float("nan"),) * 2
    return SensorNoiseMetrics(spread, 100.0 * spread / full_scale, low, high, int(ys.size),
                              (float(ts[0]), float(ts[-1])) if ts.size else (float("nan"),) * 2)
