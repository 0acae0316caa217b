"""Criteria and verdicts: a metric compared with a band, and by how much.

Bands are intervals in the metric's own unit (scipy ``find_peaks`` style: a half-open
interval is ``AtLeast`` or ``AtMost``):

================================  =================================================
``Approx(value, tolerance)``      value·(1 ∓ tolerance) (relative) or ± ``absolute``
``Between(low, high)``            low ≤ measured ≤ high
``AtLeast(low)``                  measured ≥ low
``AtMost(high)``                  measured ≤ high
``Trend(direction, along)``       monotonic in the swept parameter ``along``
``LessThanReference(ref, f)``     measured < f · (the metric ``ref`` measured elsewhere)
``GreaterThanReference(ref, f)``  measured > f · (the metric ``ref`` measured elsewhere)
================================  =================================================

:func:`evaluate` (one value), :func:`evaluate_trend` (across a sweep) and
:func:`evaluate_at` (at one sweep point) return a :class:`Verdict` that always records the measured value, the
expected band as the JSON of results.json (docs/RESULTS.md) (``{"between": [lo, hi]}``) and the *margin*: the
signed distance to the nearest band edge, positive inside, as a fraction of the band's
half-width (two-sided bands) or of the threshold's magnitude (one-sided bands; of 1 when
the threshold is 0, i.e. in the metric's unit).  A NaN measurement is an ``error`` verdict
whose reason is passed through.  :func:`check_regression` compares a value with a baseline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Literal, Sequence, Union

import numpy as np

__all__ = [
    "Approx", "Between", "AtLeast", "AtMost", "Trend", "LessThanReference",
    "GreaterThanReference", "Band", "Verdict", "Regression", "evaluate", "evaluate_trend",
    "evaluate_at", "check_regression", "KINDS", "DIRECTIONS", "margin_scale",
]

#: What a criterion is (a figures.toml row's kind): near the thesis, a threshold for use, or
#: context.
KINDS = ("fidelity", "requirement", "context", "user")  # user: a lab's own criterion
#: Which way a metric may move before it counts as a regression.
DIRECTIONS = ("higher_is_better", "lower_is_better", "two_sided")


def margin_scale(threshold: float) -> float:
    """Normaliser of a one-sided margin: |threshold|, or 1 when the threshold is 0."""
    return abs(threshold) if threshold != 0 else 1.0


@dataclass(frozen=True)
class Between:
    """``low ≤ measured ≤ high``."""

    low: float
    high: float

    def __post_init__(self):
        if not self.low <= self.high:
            raise ValueError(f"between: low {self.low} must not exceed high {self.high}")

    def interval(self) -> tuple[float, float]:
        return (self.low, self.high)

    def expected(self) -> dict:
        return {"between": [self.low, self.high]}

    #: widths of the band per unit of :meth:`margin` (the margin counts half-widths here)
    widths_per_margin: ClassVar[float] = 0.5

    def residual_frame(self, values=None, reference_value=None) -> tuple[float, float]:
        """(offset, width): a value ``x`` lies ``(x - offset) / width`` band widths out."""
        low, high = self.interval()
        return 0.0, (high - low) or margin_scale(low)

    def margin(self, measured: float) -> float:
        half = (self.high - self.low) / 2.0
        inside = min(measured - self.low, self.high - measured)
        return inside / half if half > 0 else inside / margin_scale(self.low)


@dataclass(frozen=True)
class Approx:
    """``value`` within a relative ``tolerance`` (0.25 = ±25 %) or an ``absolute`` one."""

    value: float
    tolerance: float = 0.0
    absolute: float = 0.0

    def __post_init__(self):
        if self.tolerance < 0 or self.absolute < 0:
            raise ValueError("approx: tolerances must not be negative")
        if self.tolerance == 0 and self.absolute == 0:
            raise ValueError("approx needs a tolerance: an 'about' is never an exact equality")

    def interval(self) -> tuple[float, float]:
        half = max(abs(self.value) * self.tolerance, self.absolute)
        return (self.value - half, self.value + half)

    def expected(self) -> dict:
        out = {"approx": self.value, "between": list(self.interval())}
        if self.tolerance:
            out["tolerance"] = self.tolerance
        if self.absolute:
            out["absolute"] = self.absolute
        return out

    widths_per_margin: ClassVar[float] = 0.5
    residual_frame = Between.residual_frame

    def margin(self, measured: float) -> float:
        return Between(*self.interval()).margin(measured)


class _OneSided:
    """A one-sided band: its margin counts widths of ``margin_scale(threshold)``."""

    widths_per_margin: ClassVar[float] = 1.0
    _sign: ClassVar[float]

    def residual_frame(self, values=None, reference_value=None) -> tuple[float, float]:
        """(offset, width): the margin's normaliser is the width."""
        return 0.0, margin_scale(self.threshold)

    def margin(self, measured: float) -> float:
        return self._sign * (measured - self.threshold) / margin_scale(self.threshold)


@dataclass(frozen=True)
class AtLeast(_OneSided):
    """``measured ≥ low``."""

    low: float
    _sign: ClassVar[float] = 1.0

    @property
    def threshold(self) -> float:
        return self.low

    def interval(self) -> tuple[float, float]:
        return (self.low, math.inf)

    def expected(self) -> dict:
        return {"at_least": self.low}


@dataclass(frozen=True)
class AtMost(_OneSided):
    """``measured ≤ high``."""

    high: float
    _sign: ClassVar[float] = -1.0

    @property
    def threshold(self) -> float:
        return self.high

    def interval(self) -> tuple[float, float]:
        return (-math.inf, self.high)

    def expected(self) -> dict:
        return {"at_most": self.high}


@dataclass(frozen=True)
class Trend:
    """Monotonic in the swept parameter ``along`` (a dotted catalogue key).

    ``direction = "increasing"``: the metric grows as the parameter grows.
    """

    direction: Literal["increasing", "decreasing"]
    along: str

    def __post_init__(self):
        if self.direction not in ("increasing", "decreasing"):
            raise ValueError(f"trend direction must be increasing or decreasing, "
                             f"got {self.direction!r}")

    widths_per_margin: ClassVar[float] = 1.0

    def expected(self) -> dict:
        return {"trend": self.direction, "along": self.along}

    def residual_frame(self, values=None, reference_value=None) -> tuple[float, float]:
        """(offset, width): steps are measured against the largest |value| of the sweep."""
        return 0.0, max((abs(v) for v in values or ()), default=0.0) or 1.0


@dataclass(frozen=True)
class _ReferenceBand:
    """Compared with ``factor`` times a metric measured elsewhere (``"C3:frequency_hz"``)."""

    reference: str
    factor: float = 1.0

    def __post_init__(self):
        figure, _, metric = self.reference.partition(":")
        if not figure or not metric:
            raise ValueError(f"reference must be 'FIGURE:metric', got {self.reference!r}")

    @property
    def figure(self) -> str:
        return self.reference.partition(":")[0]

    @property
    def metric(self) -> str:
        return self.reference.partition(":")[2]

    def bound(self, reference_value: float):
        """The one-sided band this is once the reference is measured."""
        return self._bound(self.factor * reference_value)

    def expected(self) -> dict:
        return {self._key: self.reference, "factor": self.factor}

    widths_per_margin: ClassVar[float] = 1.0

    def residual_frame(self, values=None, reference_value=None) -> tuple[float, float] | None:
        """(offset, width) about the threshold ``factor * reference``; None when the
        reference was not measured."""
        if reference_value is None or not math.isfinite(reference_value):
            return None
        threshold = self.factor * reference_value
        return threshold, margin_scale(threshold)


@dataclass(frozen=True)
class LessThanReference(_ReferenceBand):
    """``measured < factor · reference``."""

    _bound: ClassVar[type] = AtMost
    _key: ClassVar[str] = "less_than_reference"


@dataclass(frozen=True)
class GreaterThanReference(_ReferenceBand):
    """``measured > factor · reference``."""

    _bound: ClassVar[type] = AtLeast
    _key: ClassVar[str] = "greater_than_reference"


Band = Union[Approx, Between, AtLeast, AtMost, Trend, LessThanReference, GreaterThanReference]


@dataclass(frozen=True)
class Verdict:
    """The outcome of one criterion (one entry of ``criteria`` in results.json).

    Attributes
    ----------
    figure, metric : str
        Figure id (``"S1"``) and metric name (``"bandwidth_90deg_hz"``).
    kind : str
        ``fidelity``, ``requirement`` or ``context``.
    expected : dict
        The band as JSON, e.g. ``{"between": [8.25, 13.75], "approx": 11.0, ...}``.
    measured : float, list of float or None
        What was measured (a list for a trend); always recorded, NaN included.
    verdict : str
        ``pass``, ``fail`` or ``error``.
    reason : str
        Why, in words (for a fail: by how much; for an error: the cause).
    margin : float or None
        Signed distance to the nearest band edge, positive inside (see module docstring).
    """

    figure: str
    metric: str
    kind: str
    expected: dict
    measured: float | list | None
    verdict: Literal["pass", "fail", "error"]
    reason: str = ""
    margin: float | None = None

    @property
    def passed(self) -> bool:
        return self.verdict == "pass"

    def to_dict(self) -> dict:
        """The results.json form (docs/RESULTS.md) plus ``margin``."""
        return {"figure": self.figure, "metric": self.metric, "kind": self.kind,
                "expected": self.expected, "measured": self.measured,
                "verdict": self.verdict, "reason": self.reason, "margin": self.margin}


def _is_missing(value) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _error(figure, metric, kind, expected, measured, reason) -> Verdict:
    return Verdict(figure, metric, kind, expected, measured, "error", reason, None)


def evaluate(band: Band, measured: float | None, *, figure: str, metric: str,
             kind: str = "fidelity", reference_value: float | None = None,
             reason: str = "") -> Verdict:
    """Compare one measured value with a band.

    Parameters
    ----------
    band : Approx, Between, AtLeast, AtMost, LessThanReference or GreaterThanReference
        (use :func:`evaluate_trend` for a ``Trend``).
    measured : float or None
        The metric value; NaN or None gives an ``error`` verdict.
    reference_value : float, optional
        The other metric's value, for the reference bands.
    reason : str
        Why the metric is missing (passed through into an ``error`` verdict).
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if isinstance(band, Trend):
        raise TypeError("a trend needs a sweep: use evaluate_trend")
    expected = band.expected()
    if isinstance(band, _ReferenceBand):
        if _is_missing(reference_value):
            return _error(figure, metric, kind, expected, measured,
                          f"reference {band.reference} not measured")
        expected = {**expected, "reference_value": reference_value}
        band = band.bound(reference_value)
    if _is_missing(measured):
        return _error(figure, metric, kind, expected, None,
                      reason or f"{metric} could not be measured")
    measured = float(measured)
    margin = band.margin(measured)
    low, high = band.interval()
    inside = low <= measured <= high
    return Verdict(figure, metric, kind, expected, measured, "pass" if inside else "fail",
                   _describe(measured, low, high), margin)


def _describe(measured: float, low: float, high: float) -> str:
    """'11.3 within [8.25, 13.75]', '15.5 outside [8, 14] by 1.5', '21.2 above 10 by 11.2'."""
    if math.isinf(low) or math.isinf(high):
        bound, side = (high, "above") if math.isinf(low) else (low, "below")
        if low <= measured <= high:
            return f"{measured:.4g} {'at most' if side == 'above' else 'at least'} {bound:.4g}"
        return f"{measured:.4g} {side} {bound:.4g} by {abs(measured - bound):.4g}"
    if low <= measured <= high:
        return f"{measured:.4g} within [{low:.4g}, {high:.4g}]"
    edge = low if measured < low else high
    return f"{measured:.4g} outside [{low:.4g}, {high:.4g}] by {abs(measured - edge):.4g}"


def evaluate_trend(band: Trend, parameter_values: Sequence[float],
                   measured: Sequence[float], *, figure: str, metric: str,
                   kind: str = "fidelity", reason: str = "") -> Verdict:
    """Check that ``measured`` is strictly monotonic in ``parameter_values`` (a sweep).

    The margin is the smallest step in the required direction divided by the largest
    measured magnitude (positive when every step goes the right way).
    """
    expected = band.expected()
    x = np.asarray(parameter_values, dtype=float)
    y = np.asarray(measured, dtype=float)
    record = [float(v) for v in y]
    if x.shape != y.shape or x.size < 2:
        return _error(figure, metric, kind, expected, record,
                      "a trend needs at least two sweep points with one value each")
    if np.isnan(y).any():
        return _error(figure, metric, kind, expected, record,
                      reason or f"{metric} not measured at every sweep point")
    order = np.argsort(x)
    steps = np.diff(y[order]) * (1.0 if band.direction == "increasing" else -1.0)
    margin = float(steps.min() / max(np.abs(y).max(), np.finfo(float).tiny))
    ok = bool((steps > 0).all())
    pairs = ", ".join(f"{xv:g}→{yv:.4g}" for xv, yv in zip(x[order], y[order]))
    text = f"{metric} {'is' if ok else 'is not'} {band.direction} in {band.along}: {pairs}"
    return Verdict(figure, metric, kind, expected, record, "pass" if ok else "fail", text,
                   margin)


def evaluate_at(band: Band, parameter_values: Sequence[float], measured: Sequence[float],
                at_value: float, *, figure: str, metric: str, kind: str = "fidelity",
                reason: str = "") -> Verdict:
    """Evaluate ``band`` on the value measured at one sweep point (B6: 4.7 Hz at J = 250).

    ``at_value`` is the swept parameter's value in SI; the sweep point is matched with a
    relative tolerance of 1e-9.  A point that was not run is an ``error`` verdict.
    """
    x = np.asarray(parameter_values, dtype=float)
    hits = np.flatnonzero(np.isclose(x, at_value, rtol=1e-9, atol=0.0))
    if hits.size == 0:
        return _error(figure, metric, kind, {**band.expected(), "at": at_value}, None,
                      f"sweep point {at_value:g} was not run (ran {list(x)})")
    result = evaluate(band, float(np.asarray(measured, dtype=float)[hits[0]]), figure=figure,
                      metric=metric, kind=kind, reason=reason)
    return Verdict(result.figure, result.metric, result.kind,
                   {**result.expected, "at": at_value}, result.measured, result.verdict,
                   f"at {at_value:g}: {result.reason}", result.margin)


@dataclass(frozen=True)
class Regression:
    """Outcome of a regression check against a baseline run.

    ``change`` = current − baseline (metric unit); ``allowed`` = the largest change in the
    bad direction that is tolerated; ``regressed`` when the bad-direction change exceeds it.
    """

    regressed: bool
    change: float
    allowed: float
    reason: str


def check_regression(current: float, baseline: float | None, *, tolerance: float,
                     direction: str, absolute: float = 0.0) -> Regression:
    """Has a metric moved beyond its tolerance in the bad direction?

    Parameters
    ----------
    current, baseline : float
        This run's and the baseline run's value; no (or NaN) baseline never regresses,
        a NaN current value with a finite baseline always does.
    tolerance : float
        Allowed change as a fraction of |baseline| (0.1 = 10 %).
    direction : {"higher_is_better", "lower_is_better", "two_sided"}
    absolute : float
        Floor of the allowed change in the metric's unit (for metrics near zero).
    """
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be one of {DIRECTIONS}, got {direction!r}")
    if tolerance < 0 or absolute < 0:
        raise ValueError("regression tolerances must not be negative")
    if _is_missing(baseline):
        return Regression(False, math.nan, math.nan, "no baseline")
    allowed = max(tolerance * abs(baseline), absolute)
    if _is_missing(current):
        return Regression(True, math.nan, allowed, "not measured in this run")
    change = float(current) - float(baseline)
    bad = {"higher_is_better": -change, "lower_is_better": change,
           "two_sided": abs(change)}[direction]
    regressed = bad > allowed
    text = (f"{baseline:.4g} → {current:.4g} (change {change:+.4g}, "
            f"allowed {allowed:.4g}, {direction})")
    return Regression(regressed, change, allowed, ("regressed: " if regressed else "") + text)
