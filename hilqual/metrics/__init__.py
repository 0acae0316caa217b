"""Metrics of a trace, defined once and usable on simulated and recorded data.

Every function takes raw arrays (time [s] and signals), returns a frozen
dataclass with documented fields, a ``reasons`` mapping for the values that
are nan, and ``as_metrics()`` giving ``{metric_name: (value, unit)}``, each name
snake_case with its unit as suffix (:func:`hilqual.units.metric_unit`).  Bad input
raises :class:`hilqual.errors.TraceError` naming the column.

Step response
    step_metrics, detect_step_time, StepMetrics
Frequency response
    frequency_response, frequency_metrics, chirp_metrics, bandwidth_phase,
    bandwidth_db, magnitude_slope, fit_second_order_delay, FrequencyResponse,
    FrequencyMetrics, SecondOrderDelayFit
Control effort
    effort_share, effort_at_frequency, ChirpSchedule, EffortMetrics
Oscillation
    oscillation_metrics, OscillationMetrics
Noise
    noise_share, sensor_noise, NoiseMetrics, SensorNoiseMetrics
Tracking and comparison
    tracking_error, recovery_time, compare_traces, common_time_base, estimate_shift,
    funnel_check, TrackingMetrics, ComparisonMetrics, FunnelResult
Tolerance tubes (a run against the tube around a reference, CSV-compare's rectangles)
    tube_compare, tube_bounds, TubeResult
Levels (window statistics, peaks, plateaus)
    hilqual.metrics.levels: window_mean, window_slope, rise_over_baseline, peak_lag,
    cycle_growth, plateaus, plateau_statistic, ... ; MetricUndefined
Whole-record health (requirement H1)
    record_health, HealthMetrics, HealthProblem

Names are read from their module when first used (PEP 562 ``__getattr__``): importing one
module of the package, e.g. ``hilqual.metrics.health`` for the report's labels, does not
import the frequency-response code and scipy.signal with it.
"""

from __future__ import annotations

import importlib

#: module of the package -> the names it gives the package
_MODULES = {
    "_common": ("MetricResult",),
    "step": ("step_metrics", "detect_step_time", "StepMetrics"),
    "frequency": ("frequency_response", "bandwidth_phase", "bandwidth_db", "magnitude_slope",
                  "FrequencyResponse"),
    "chirp": ("frequency_metrics", "chirp_metrics", "fit_second_order_delay",
              "FrequencyMetrics", "SecondOrderDelayFit"),
    "effort": ("effort_share", "effort_at_frequency", "ChirpSchedule", "EffortMetrics"),
    "oscillation": ("oscillation_metrics", "OscillationMetrics"),
    "noise": ("noise_share", "sensor_noise", "SensorNoiseMetrics", "NoiseMetrics"),
    "tracking": ("tracking_error", "recovery_time", "compare_traces", "common_time_base",
                 "estimate_shift", "funnel_check", "TrackingMetrics", "ComparisonMetrics",
                 "FunnelResult"),
    "levels": ("MetricUndefined",),
    "health": ("record_health", "HealthMetrics", "HealthProblem"),
}
_WHERE = {name: module for module, names in _MODULES.items() for name in names}

__all__ = [name for names in _MODULES.values() for name in names]


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
