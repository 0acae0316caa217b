"""The metric-result contract: fields declared with ``metric`` are what ``as_metrics`` reports."""

from dataclasses import dataclass

import numpy as np

from hilqual.metrics import (
    ComparisonMetrics,
    EffortMetrics,
    FrequencyMetrics,
    FunnelResult,
    HealthMetrics,
    NoiseMetrics,
    OscillationMetrics,
    SecondOrderDelayFit,
    StepMetrics,
    TrackingMetrics,
)
from hilqual.metrics._common import SIGNAL_UNIT, MetricResult, _metric_fields, metric


@dataclass(frozen=True)
class _Example(MetricResult):
    plain: float
    first: float = metric("s")
    renamed: float = metric(SIGNAL_UNIT, "example_renamed")
    defaulted: float = metric("%", default=float("nan"))


def test_as_metrics_reports_the_metric_fields_in_order_with_names_and_units():
    m = _Example(1.0, 2.0, 3.0, unit="psi")
    out = m.as_metrics(prefix="p_")
    assert list(out) == ["p_first", "p_example_renamed", "p_defaulted"]  # field order
    assert out["p_first"] == (2.0, "s")
    assert out["p_example_renamed"] == (3.0, "psi")  # SIGNAL_UNIT -> the signal's unit
    value, unit = out["p_defaulted"]
    assert np.isnan(value) and unit == "%"


# (attribute, metric name, unit) of every metric result, as the per-class tables had them
# before the fields carried them: results.json's names and order depend on these
EXPECTED = {
    StepMetrics: (("rise_time_s", "rise_time_s", "s"), ("settling_time_s", "settling_time_s", "s"),
                  ("overshoot_pct", "overshoot_pct", "%"), ("undershoot_pct", "undershoot_pct", "%"),
                  ("peak_value", "peak_value", SIGNAL_UNIT), ("peak_time_s", "peak_time_s", "s"),
                  ("steady_state_error", "steady_state_error", "1"), ("delay_s", "delay_s", "s")),
    FrequencyMetrics: (("bandwidth_90deg_hz", "bandwidth_90deg_hz", "Hz"),
                       ("bandwidth_3db_hz", "bandwidth_3db_hz", "Hz"),
                       ("low_frequency_gain", "low_frequency_gain", "1"),
                       ("magnitude_slope_db_per_decade", "magnitude_slope_db_per_decade",
                        "dB/decade")),
    SecondOrderDelayFit: (("natural_frequency_hz", "natural_frequency_hz", "Hz"),
                          ("damping_ratio", "damping_ratio", "1"), ("delay_s", "delay_s", "s"),
                          ("fit_error", "fit_error", "1")),
    EffortMetrics: (("peak_share_pct", "effort_peak_share_pct", "%"),
                    ("rms_share_pct", "effort_rms_share_pct", "%")),
    OscillationMetrics: (("frequency_hz", "frequency_hz", "Hz"),
                         ("damping_ratio", "damping_ratio", "1"),
                         ("natural_frequency_hz", "natural_frequency_hz", "Hz"),
                         ("log_decrement", "log_decrement", "1")),
    NoiseMetrics: (("share_pct", "noise_share_pct", "%"),),
    TrackingMetrics: (("rms_error", "tracking_rms_error", SIGNAL_UNIT),
                      ("peak_error", "tracking_peak_error", SIGNAL_UNIT)),
    FunnelResult: (("outside_pct", "funnel_outside_pct", "%"),
                   ("max_excess", "funnel_max_excess", SIGNAL_UNIT)),
    ComparisonMetrics: (("shift_s", "time_shift_s", "s"), ("nrmse", "nrmse", "1"),
                        ("correlation", "correlation", "1"),
                        ("rms_error", "rms_error", SIGNAL_UNIT),
                        ("peak_error", "peak_error", SIGNAL_UNIT)),
    HealthMetrics: (),
}


def test_every_metric_result_declares_the_design_names():
    for cls, expected in EXPECTED.items():
        assert _metric_fields(cls) == expected, cls.__name__
