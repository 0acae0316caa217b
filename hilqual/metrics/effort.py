"""Control effort: the share of the available actuator torque a controller uses.

``share = |effort| / available`` (in %).  Over a window the peak and the RMS
share are reported.  During a chirp the share *at a frequency* is the share
over the few periods around the time at which the chirp's instantaneous
frequency equals it (thesis S2: torque at the −90° frequency); the chirp's
schedule (:class:`ChirpSchedule`) maps time to frequency.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hilqual.errors import TraceError
from hilqual.metrics._common import MetricResult, metric
from hilqual.metrics._validate import as_signal, as_time, window_mask

__all__ = ["ChirpSchedule", "EffortMetrics", "effort_share", "effort_at_frequency"]

_METHODS = ("linear", "logarithmic")


@dataclass(frozen=True)
class ChirpSchedule:
    """Instantaneous frequency of a chirp (as :func:`scipy.signal.chirp`).

    Attributes
    ----------
    f0_hz, f1_hz : float
        Frequencies at the start and at the end of the sweep [Hz].
    t0_s : float
        Start of the sweep [s].
    duration_s : float
        Length of the sweep [s].
    method : {"linear", "logarithmic"}
        ``f(t) = f0 + (f1 - f0) τ / T`` or ``f(t) = f0 (f1 / f0)^(τ / T)``, ``τ = t - t0``.
    """

    f0_hz: float
    f1_hz: float
    t0_s: float
    duration_s: float
    method: str = "linear"

    def __post_init__(self):
        if self.method not in _METHODS:
            raise ValueError(f"method must be one of {_METHODS}, got {self.method!r}")
        if self.duration_s <= 0 or self.f0_hz <= 0 or self.f1_hz <= 0:
            raise ValueError("chirp frequencies and duration must be positive")

    def frequency_at(self, t) -> np.ndarray:
        """Instantaneous frequency [Hz] at times ``t`` [s] (held outside the sweep)."""
        tau = np.clip((np.asarray(t, dtype=float) - self.t0_s) / self.duration_s, 0.0, 1.0)
        if self.method == "linear":
            return self.f0_hz + (self.f1_hz - self.f0_hz) * tau
        return self.f0_hz * (self.f1_hz / self.f0_hz) ** tau

    def time_at(self, frequency_hz: float) -> float:
        """Time [s] at which the sweep passes ``frequency_hz`` [Hz].

        Raises
        ------
        ValueError
            The frequency is outside the sweep.
        """
        lo, hi = sorted((self.f0_hz, self.f1_hz))
        if not lo <= frequency_hz <= hi:
            raise ValueError(f"{frequency_hz:g} Hz is outside the chirp's [{lo:g}, {hi:g}] Hz")
        if self.method == "linear":
            tau = (frequency_hz - self.f0_hz) / (self.f1_hz - self.f0_hz)
        else:
            tau = np.log(frequency_hz / self.f0_hz) / np.log(self.f1_hz / self.f0_hz)
        return float(self.t0_s + tau * self.duration_s)


@dataclass(frozen=True)
class EffortMetrics(MetricResult):
    """Effort as a share of the available value.

    Attributes
    ----------
    peak_share_pct : float
        ``100 * max|effort| / available`` over the window [%].
    rms_share_pct : float
        ``100 * rms(effort) / available`` over the window [%].
    window_s : (float, float)
        The window used [s].
    frequency_hz : float
        The chirp frequency the window is centred on [Hz] (nan for a plain window).
    """

    peak_share_pct: float = metric("%", "effort_peak_share_pct")
    rms_share_pct: float = metric("%", "effort_rms_share_pct")
    window_s: tuple[float, float]
    frequency_hz: float = float("nan")


def effort_share(t, effort, available: float, *, window=None, name: str = "effort") -> EffortMetrics:
    """Peak and RMS share of ``available`` used by ``effort`` over a window.

    Parameters
    ----------
    t, effort : array_like
        Time [s] and effort, e.g. torque command [N·m].
    available : float
        Available effort, e.g. torque limit [same unit], > 0.
    window : (float or None, float or None), optional
        ``(start_s, end_s)``; default the whole record.
    """
    if not available > 0:
        raise ValueError(f"available must be positive, got {available!r}")
    t = as_time(t)
    e = as_signal(effort, t, name)
    sel = window_mask(t, window)
    part = e[sel]
    return EffortMetrics(
        peak_share_pct=100.0 * float(np.max(np.abs(part))) / available,
        rms_share_pct=100.0 * float(np.sqrt(np.mean(part**2))) / available,
        window_s=(float(t[sel][0]), float(t[sel][-1])),
    )


def effort_at_frequency(t, effort, available: float, chirp: ChirpSchedule,
                        frequency_hz: float, *, periods: float = 2.0,
                        name: str = "effort") -> EffortMetrics:
    """Effort share while the chirp passes ``frequency_hz``.

    The window holds ``periods`` periods of ``frequency_hz`` centred on
    ``chirp.time_at(frequency_hz)``.  A nan frequency (e.g. a −90° bandwidth
    that was never reached) gives nan shares with the reason.

    Raises
    ------
    TraceError
        The window falls outside the record.
    """
    if not np.isfinite(frequency_hz):
        why = "no frequency given (nan): the phase never reached the target"
        nan = float("nan")
        return EffortMetrics(nan, nan, (nan, nan), frequency_hz, reasons={
            "effort_peak_share_pct": why, "effort_rms_share_pct": why})
    centre = chirp.time_at(frequency_hz)
    half = 0.5 * periods / frequency_hz
    t = as_time(t)
    if centre - half < t[0] or centre + half > t[-1]:
        raise TraceError(
            f"the window {centre - half:g}…{centre + half:g} s around {frequency_hz:g} Hz "
            f"is outside the record [{t[0]:g}, {t[-1]:g}] s", key=name)
    share = effort_share(t, effort, available, window=(centre - half, centre + half), name=name)
    return EffortMetrics(share.peak_share_pct, share.rms_share_pct, share.window_s, frequency_hz)
