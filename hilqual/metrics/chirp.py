"""The metrics of a frequency response read together -- bandwidths, low-frequency gain, slope
above the bandwidth (:mod:`hilqual.metrics.frequency`) -- and its low-order fit, a second
order with a delay (least squares on the valid bins, :func:`scipy.optimize.least_squares`);
:func:`chirp_metrics` is the whole family from a chirp record."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from hilqual.metrics._common import MetricResult, metric
from hilqual.metrics.frequency import (SLOPE_BAND, FrequencyResponse, db_crossing,
                                       frequency_response, magnitude_slope, phase_crossing)

if TYPE_CHECKING:  # python-control is imported when a transfer function is asked for
    import control

__all__ = ["FrequencyMetrics", "SecondOrderDelayFit", "fit_second_order_delay",
           "frequency_metrics", "chirp_metrics"]


@dataclass(frozen=True)
class SecondOrderDelayFit(MetricResult):
    """Fit of ``K wn^2 / (s^2 + 2 zeta wn s + wn^2) * exp(-s delay)`` to a response.

    Attributes
    ----------
    gain : float
        Static gain ``K`` [output unit / input unit].
    natural_frequency_hz : float
        ``wn / 2π`` [Hz].
    damping_ratio : float
        ``zeta`` [1].
    delay_s : float
        Pure delay [s].
    fit_error : float
        RMS of ``|H_fit - H| / |H|`` over the fitted bins [1].
    """

    gain: float
    natural_frequency_hz: float = metric("Hz")
    damping_ratio: float = metric("1")
    delay_s: float = metric("s")
    fit_error: float = metric("1")

    def evaluate(self, frequency_hz) -> np.ndarray:
        """Complex response of the fitted model at ``frequency_hz`` [Hz]."""
        return _model((self.gain, self.natural_frequency_hz, self.damping_ratio, self.delay_s),
                      np.asarray(frequency_hz, dtype=float))

    def transfer_function(self) -> control.TransferFunction:
        """The rational part as a python-control transfer function (without the delay)."""
        import control

        wn = 2 * np.pi * self.natural_frequency_hz
        return control.tf([self.gain * wn**2], [1.0, 2 * self.damping_ratio * wn, wn**2])


def _model(p, f):
    gain, fn, zeta, delay = p
    s = 2j * np.pi * f
    wn = 2 * np.pi * fn
    return gain * wn**2 / (s**2 + 2 * zeta * wn * s + wn**2) * np.exp(-s * delay)


def fit_second_order_delay(fr: FrequencyResponse, *, f_max_hz: float | None = None
                           ) -> SecondOrderDelayFit:
    """Least-squares fit of a second-order system with delay to the valid bins.

    The residual is the complex logarithm of ``H_fit / H`` (log-magnitude and
    unwrapped phase), so every bin weighs the same whatever its gain.

    Parameters
    ----------
    fr : FrequencyResponse
    f_max_hz : float, optional
        Highest frequency fitted [Hz]; default 3 times the −90° bandwidth (all
        valid bins when that is nan).
    """
    from scipy.optimize import least_squares

    f90, _ = phase_crossing(fr, -90.0)
    f, h, ph = fr.valid_frequency_hz, fr.response[fr.valid], np.radians(fr.phase_deg)
    if f_max_hz is None and np.isfinite(f90):
        f_max_hz = 3.0 * f90
    sel = f <= (np.inf if f_max_hz is None else f_max_hz)
    if np.count_nonzero(sel) < 5:
        nan = float("nan")
        why = "fewer than 5 valid bins to fit"
        return SecondOrderDelayFit(nan, nan, nan, nan, nan, reasons={
            k: why for k in ("natural_frequency_hz", "damping_ratio", "delay_s", "fit_error")})
    f, h, ph = f[sel], h[sel], ph[sel]
    target = np.log(np.abs(h)) + 1j * ph

    def residual(p):
        model = _model(p, f)
        phase_m = np.unwrap(np.angle(model))
        phase_m -= 2 * np.pi * np.round((phase_m[0] - ph[0]) / (2 * np.pi))
        diff = np.log(np.abs(model)) + 1j * phase_m - target
        return np.concatenate([diff.real, diff.imag])

    fn0 = f90 if np.isfinite(f90) else float(np.median(f))
    start = (float(np.abs(h[0])), fn0, 0.7, 0.0)
    bounds = ([0.0, 1e-6, 1e-3, 0.0], [np.inf, np.inf, 10.0, 10.0 / fn0])
    sol = least_squares(residual, start, bounds=bounds, x_scale=(start[0], fn0, 1.0, 0.1 / fn0))
    gain, fn, zeta, delay = (float(v) for v in sol.x)
    err = float(np.sqrt(np.mean(np.abs(_model(sol.x, f) / h - 1) ** 2)))
    return SecondOrderDelayFit(gain, fn, zeta, delay, err)


@dataclass(frozen=True)
class FrequencyMetrics(MetricResult):
    """Metrics of a frequency response (see the module docstring).

    Attributes
    ----------
    bandwidth_90deg_hz, bandwidth_3db_hz : float
        Bandwidths [Hz].
    low_frequency_gain : float
        Reference gain of the −3 dB bandwidth [output unit / input unit].
    magnitude_slope_db_per_decade : float
        Slope above the bandwidth [dB/decade].
    response : FrequencyResponse
        The estimate the metrics were read from.
    fit : SecondOrderDelayFit or None
        The low-order fit, when asked for.
    """

    bandwidth_90deg_hz: float = metric("Hz")
    bandwidth_3db_hz: float = metric("Hz")
    low_frequency_gain: float = metric("1")
    magnitude_slope_db_per_decade: float = metric("dB/decade")
    response: FrequencyResponse = field(repr=False)
    fit: SecondOrderDelayFit | None = None

    def as_metrics(self, prefix: str = "") -> dict[str, tuple[float, str]]:
        """Bandwidth metrics, plus the fit's (``natural_frequency_hz``, ``damping_ratio``,
        ``delay_s``, ``fit_error``) when there is one."""
        out = super().as_metrics(prefix)
        if self.fit is not None:
            out.update(self.fit.as_metrics(prefix))
        return out

    def reason_for(self, metric_name: str, prefix: str = "") -> str | None:
        """The reason a metric is nan (looked up in the fit too), or None."""
        own = super().reason_for(metric_name, prefix)
        if own is None and self.fit is not None:
            return self.fit.reason_for(metric_name, prefix)
        return own


def frequency_metrics(fr: FrequencyResponse, *, fit: bool = False, db_drop: float = -3.0,
                      low_frequency_hz: float | None = None) -> FrequencyMetrics:
    """Bandwidths, low-frequency gain and slope of a response, and optionally the fit.

    The slope is taken over ``SLOPE_BAND`` times the −90° bandwidth (the −3 dB
    one when the phase never reaches −90°).
    """
    reasons: dict[str, str] = {}
    f90, why90 = phase_crossing(fr, -90.0)
    f3, gain, why3 = db_crossing(fr, db_drop, low_frequency_hz)
    if why90:
        reasons["bandwidth_90deg_hz"] = why90
    if why3:
        reasons["bandwidth_3db_hz"] = why3
    base = f90 if np.isfinite(f90) else f3
    slope = float("nan")
    if np.isfinite(base):
        slope = magnitude_slope(fr, SLOPE_BAND[0] * base, SLOPE_BAND[1] * base)
    if np.isnan(slope):
        reasons["magnitude_slope_db_per_decade"] = (
            "no bandwidth, or fewer than 3 valid bins between 2 and 10 times the bandwidth")
    fitted = fit_second_order_delay(fr) if fit else None
    return FrequencyMetrics(f90, f3, gain, slope, fr, fitted, reasons=reasons)


def chirp_metrics(t, u, y, *, fit: bool = False, **options) -> FrequencyMetrics:
    """:func:`frequency_metrics` of :func:`frequency_response` ``(t, u, y, **options)``."""
    return frequency_metrics(frequency_response(t, u, y, **options), fit=fit)
