"""Typed options of the catalogue's metric kinds (``[[metrics]] options = {...}``).

One pydantic model per kind, unknown keys forbidden, every value parsed once into SI: a
typo (``t_stpe``) is an error when the catalogue loads, with a "did you mean", never a
silent fall-back to a default.  The registry of kinds (:data:`hilqual.qualify.kinds.METRIC_KINDS`)
names each kind's model and validates a spec's options with it
(:func:`hilqual.qualify.kinds.parse_options`); the kind's function reads the typed model.

Options every kind takes:

``smooth``   a time: ``output`` and ``columns`` pass a centred moving average of that length
             first (the pressure sensors' noise exceeds a ±5 % band of a 200 psi step; the
             thesis read settling off its plots)
``of``, ``op``  the metric is computed from two metrics measured before it
             (``op = "ratio" | "difference"``), no trace needed
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from hilqual.metrics.defaults import COHERENCE_MIN, SETTLING_BAND
from hilqual.units import parse_any_quantity, quantity_problem

__all__ = ["MetricOptions", "STEP_FIELDS", "EFFORT_FIELDS", "OSCILLATION_FIELDS",
           "EMULATION_QUANTITIES"]


def _time(value: Any) -> float:
    seconds, problem = quantity_problem(value, "[time]")
    if problem is not None:
        raise ValueError(problem)
    return seconds


def _quantity(value: Any) -> float:
    """Any quantity in SI base units (a level in the signal's unit: psi -> Pa, ...)."""
    return float(parse_any_quantity(value)[0])


Time = Annotated[float, BeforeValidator(_time)]
Quantity = Annotated[float, BeforeValidator(_quantity)]
TimeWindow = tuple[Time, Time]

#: fields of :class:`hilqual.metrics.StepMetrics` a step metric may report
STEP_FIELDS = ("settling_time_s", "rise_time_s", "overshoot_pct", "undershoot_pct",
               "peak_time_s", "delay_s", "steady_state_error")
#: fields of :class:`hilqual.metrics.EffortMetrics`
EFFORT_FIELDS = ("peak_share_pct", "rms_share_pct")
OSCILLATION_FIELDS = ("frequency_hz", "damping_ratio", "decay_time_s")
#: closed-form figures of :mod:`hilqual.environments.feasibility`
EMULATION_QUANTITIES = ("loop_gain_ratio", "oil_column_frequency_hz", "reflected_inertia_kg_m2",
                        "motor_hose_frequency_hz", "moment_arm_m")


class MetricOptions(BaseModel):
    """Options every kind takes (see the module docstring).

    ``_needs``: the option a kind cannot do without (unless it is derived with ``of``) and an
    example of it, for the error message.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)
    _needs: ClassVar[tuple[str, str] | None] = None

    smooth: Time | None = None
    of: tuple[str, str] | None = None
    op: Literal["ratio", "difference"] = "ratio"

    @model_validator(mode="after")
    def _smooth_positive(self):
        if self.smooth is not None and self.smooth <= 0:
            raise ValueError(f"smooth must be a positive time, got {self.smooth:g} s")
        return self

    @model_validator(mode="after")
    def _needed(self):
        if self._needs is not None and self.of is None:
            name, example = self._needs
            if getattr(self, name) in (None, ()):
                raise ValueError(f"needs {name}, e.g. {example}")
        return self


class StepOptions(MetricOptions):
    """``t_step`` (one time or a list: the worst of several steps), settling ``band``
    (fraction of the step), the StepMetrics ``field``, ``span`` (analysis window after a step)."""

    _needs = ("t_step", 't_step = "2 s"')

    t_step: tuple[Time, ...] | None = None
    band: float = Field(default=SETTLING_BAND, gt=0.0, lt=1.0)
    field: Literal[STEP_FIELDS] = "settling_time_s"
    span: Time = 1.5

    @model_validator(mode="after")
    def _span_positive(self):
        if self.span <= 0:
            raise ValueError(f"span must be a positive time (the window read after each step), "
                             f"got {self.span:g} s")
        return self

    @model_validator(mode="before")
    @classmethod
    def _one_or_more(cls, data):
        if isinstance(data, dict) and "t_step" in data and not isinstance(data["t_step"], list):
            data = {**data, "t_step": [data["t_step"]]}
        return data


class ChirpOptions(MetricOptions):
    """``field`` (default the metric name; ``second_order_fit_error_pct`` = the fit's relative
    error); the band and estimator of :func:`hilqual.metrics.frequency_response`."""

    field: Literal["bandwidth_90deg_hz", "bandwidth_3db_hz", "magnitude_slope_db_per_decade",
                   "second_order_fit_error_pct"] | None = None
    f_min_hz: float | None = Field(default=None, gt=0.0)
    f_max_hz: float | None = Field(default=None, gt=0.0)
    segment_s: Time | None = None
    coherence_min: float = Field(default=COHERENCE_MIN, gt=0.0, le=1.0)


class EffortOptions(MetricOptions):
    """Torque share over ``periods`` periods around the frequency ``at_metric`` measured before."""

    _needs = ("at_metric", 'at_metric = "bandwidth_90deg_hz"')

    at_metric: str | None = None
    periods: float = Field(default=2.0, gt=0.0)
    field: Literal[EFFORT_FIELDS] = "peak_share_pct"


class DelayOptions(MetricOptions):
    """Time from ``t_step`` to the first sample of ``output`` that differs from its value there."""

    _needs = ("t_step", 't_step = "0.5 s"')

    t_step: Time | None = None


class NoiseOptions(MetricOptions):
    """Standard deviation share of ``full_scale`` (default the rig's torque limit)."""

    full_scale: Quantity | None = None
    detrend: Literal["constant", "linear"] = "constant"


class SpectrumOptions(MetricOptions):
    """A sensor's reading at a steady hold (:func:`hilqual.metrics.sensor_noise`):
    ``statistic`` = its peak-to-peak share of ``full_scale`` (default the sensor's own) or the
    frequency of the lower / higher of its two strongest spectral lines at or above
    ``min_line``."""

    statistic: Literal["peak_to_peak_share_pct", "line_low_hz", "line_high_hz"] = \
        "peak_to_peak_share_pct"
    full_scale: Quantity | None = None
    min_line: Quantity = 10.0


class TrackingOptions(MetricOptions):
    """``statistic`` of ``output - input`` over the window; ``pairs`` = more [input, output]
    column pairs, the worst pair is kept (a requirement over both motors)."""

    statistic: Literal["peak", "rms", "nrmse_pct", "relative_rms_pct", "recovery"] = "rms"
    after: Time | None = None
    tolerance: Quantity | None = None
    pairs: tuple[tuple[str, str], ...] = ()

    @model_validator(mode="after")
    def _recovery(self):
        if self.statistic == "recovery" and (self.after is None or self.tolerance is None):
            raise ValueError("statistic 'recovery' needs after (a time) and tolerance (a level)")
        return self


class PeakOptions(MetricOptions):
    """See :mod:`hilqual.metrics.levels`: ``max`` | ``abs_max`` | ``rise`` | ``cycle_growth`` |
    ``peak_lag`` | ``error_at_peak_pct`` over ``columns`` (default ``[output]``)."""

    statistic: Literal["max", "abs_max", "rise", "cycle_growth", "peak_lag",
                       "error_at_peak_pct"] = "max"
    columns: tuple[str, ...] | None = None
    baseline: TimeWindow = (0.0, 0.5)
    cycles: tuple[TimeWindow, ...] = ()
    reference: Quantity | None = None

    @model_validator(mode="after")
    def _statistic_needs(self):
        if self.statistic == "cycle_growth" and len(self.cycles) < 2:
            raise ValueError("statistic 'cycle_growth' needs cycles = [[start, stop], ...] (two or more)")
        if self.statistic == "peak_lag" and (self.columns is None or len(self.columns) != 2):
            raise ValueError("statistic 'peak_lag' needs columns = [first, second]")
        return self


class MinOptions(MetricOptions):
    """Minimum of ``output`` over the window."""


class MeanOptions(MetricOptions):
    """Mean of ``output`` (minus the column ``minus``) over the window."""

    minus: str | None = None


class SlopeOptions(MetricOptions):
    """Least-squares slope of ``output`` over the window [unit/s]."""


class SteadyStateOptions(MetricOptions):
    """Plateaus of ``input`` (runs of a constant reference at least ``min_dwell`` long); the last
    ``settled_share`` of each; see :func:`hilqual.metrics.levels.plateau_statistic`."""

    statistic: Literal["max_abs_error", "max_rel_error_pct", "max_mean", "variation",
                       "p2p_ratio"] = "max_abs_error"
    min_dwell: Time = 0.3
    settled_share: float = Field(default=0.5, gt=0.0, le=1.0)
    above: Quantity | None = None
    below: Quantity | None = None
    levels: tuple[Quantity, Quantity] | None = None
    windows: tuple[TimeWindow, TimeWindow] | None = None
    holdable_only: bool = False

    @model_validator(mode="after")
    def _ratio(self):
        if self.statistic == "p2p_ratio" and self.levels is None and self.windows is None:
            raise ValueError("statistic 'p2p_ratio' needs levels = [a, b] or windows = [[..], [..]]")
        return self


class OscillationOptions(MetricOptions):
    """``field`` of :func:`hilqual.metrics.oscillation_metrics` over the window."""

    field: Literal[OSCILLATION_FIELDS] = "frequency_hz"
    noise_sigmas: float | None = Field(default=None, gt=0.0)
    min_amplitude: float | None = Field(default=None, ge=0.0)


class RigParameterOptions(MetricOptions):
    """A rig-file value read back (a configuration check): ``parameter`` or ``parameters``
    (summed), ``times`` a factor, ``minus_parameter`` subtracted, ``from_unit`` the SI unit
    of the derived value, converted to the metric's unit."""

    parameter: str | None = None
    parameters: tuple[str, ...] = ()
    times: float = 1.0
    minus_parameter: str | None = None
    from_unit: str | None = None

    @model_validator(mode="after")
    def _one(self):
        if self.of is None and (self.parameter is None) == (not self.parameters):
            raise ValueError("give either parameter = \"section.key\" or parameters = [...]")
        return self

    @property
    def keys(self) -> tuple[str, ...]:
        return self.parameters or (self.parameter,)


class CompareReferenceOptions(MetricOptions):
    """Peak of ``output`` over the peak of a reference trace's column."""

    _needs = ("reference", 'reference = "<file in reference_data/backhoe/traces>"')

    reference: str | None = None
    reference_column: str | None = None


class EmulationOptions(MetricOptions):
    """A closed-form figure of the environment on the rig; ``at`` reads the moment arm then."""

    _needs = ("quantity", f"quantity = one of {', '.join(EMULATION_QUANTITIES)}")

    quantity: Literal[EMULATION_QUANTITIES] | None = None
    at: Time | None = None
