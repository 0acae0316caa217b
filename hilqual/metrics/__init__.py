"""Metrics of a trace, defined once and usable on simulated and recorded data (DESIGN.md §6).

Every function takes raw arrays (time [s] and signals), returns a frozen
dataclass with documented fields, a ``reasons`` mapping for the values that
are nan, and ``as_metrics()`` giving ``{metric_name: (value, unit)}`` with the
names of DESIGN.md §9.  Bad input raises :class:`hilqual.errors.TraceError`
naming the column.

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
"""

from hilqual.metrics._common import MetricResult
from hilqual.metrics.effort import ChirpSchedule, EffortMetrics, effort_at_frequency, effort_share
from hilqual.metrics.frequency import (
    FrequencyMetrics,
    FrequencyResponse,
    SecondOrderDelayFit,
    bandwidth_db,
    bandwidth_phase,
    chirp_metrics,
    fit_second_order_delay,
    frequency_metrics,
    frequency_response,
    magnitude_slope,
)
from hilqual.metrics.health import HealthMetrics, HealthProblem, record_health
from hilqual.metrics.levels import MetricUndefined
from hilqual.metrics.noise import NoiseMetrics, SensorNoiseMetrics, noise_share, sensor_noise
from hilqual.metrics.oscillation import OscillationMetrics, oscillation_metrics
from hilqual.metrics.step import StepMetrics, detect_step_time, step_metrics
from hilqual.metrics.tracking import (
    ComparisonMetrics,
    FunnelResult,
    TrackingMetrics,
    common_time_base,
    compare_traces,
    estimate_shift,
    funnel_check,
    recovery_time,
    tracking_error,
)
from hilqual.metrics.tube import TubeResult, tube_bounds, tube_compare

__all__ = [
    "MetricResult",
    # step
    "step_metrics",
    "detect_step_time",
    "StepMetrics",
    # frequency
    "frequency_response",
    "frequency_metrics",
    "chirp_metrics",
    "bandwidth_phase",
    "bandwidth_db",
    "magnitude_slope",
    "fit_second_order_delay",
    "FrequencyResponse",
    "FrequencyMetrics",
    "SecondOrderDelayFit",
    # effort
    "effort_share",
    "effort_at_frequency",
    "ChirpSchedule",
    "EffortMetrics",
    # oscillation
    "oscillation_metrics",
    "OscillationMetrics",
    # noise
    "noise_share",
    "sensor_noise",
    "SensorNoiseMetrics",
    "NoiseMetrics",
    # tracking
    "tracking_error",
    "recovery_time",
    "compare_traces",
    "common_time_base",
    "estimate_shift",
    "funnel_check",
    "tube_compare",
    "tube_bounds",
    "TubeResult",
    "TrackingMetrics",
    "ComparisonMetrics",
    "FunnelResult",
    # levels
    "MetricUndefined",
    # health
    "record_health",
    "HealthMetrics",
    "HealthProblem",
]
