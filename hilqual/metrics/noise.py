"""Noise of a signal in steady state as a share of a full scale (thesis: torque noise).

``share = 100 * std(y - trend) / full_scale`` over a steady window, where the
trend is the window's mean (``detrend="constant"``, default), its least-squares
line (``"linear"``, for a slowly drifting operating point).  The standard
deviation uses ``ddof=1`` (``ddof=2`` after a linear trend).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hilqual.metrics._common import MetricResult, metric
from hilqual.metrics._validate import as_signal, as_time, window_mask

__all__ = ["NoiseMetrics", "noise_share"]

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
        ``as_metrics(prefix="torque_")`` gives ``torque_noise_share_pct`` (DESIGN §9).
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
