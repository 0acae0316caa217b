"""Shared pieces of the metric results: the ``as_metrics`` contract and crossings.

Every metric function returns a frozen dataclass.  A value that cannot be
computed is ``nan`` and :attr:`MetricResult.reasons` says why, keyed by the
metric name (snake_case, the unit as its suffix: ``settling_time_s``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

__all__ = ["MetricResult", "SIGNAL_UNIT", "metric", "first_crossing", "last_exit",
           "interp_time"]

#: placeholder unit of a metric in the units of the analysed signal
SIGNAL_UNIT = "<signal>"
#: key of a metric field's ``(metric_name, unit)`` in its dataclass field metadata
_METRIC_KEY = "hilqual.metric"


def metric(unit: str, name: str | None = None, **kwargs: Any) -> Any:
    """A field of a :class:`MetricResult` that :meth:`~MetricResult.as_metrics` reports.

    Parameters
    ----------
    unit : str
        The metric's unit, or :data:`SIGNAL_UNIT` for the analysed signal's unit.
    name : str, optional
        Its metric name; default the attribute's own name.
    **kwargs
        Passed on to :func:`dataclasses.field` (``default`` ...).
    """
    return field(metadata={_METRIC_KEY: (name, unit)}, **kwargs)


@functools.cache
def _metric_fields(cls: type) -> tuple[tuple[str, str, str], ...]:
    """``(attribute, metric_name, unit)`` of the :func:`metric` fields of ``cls``, in order."""
    out = []
    for f in fields(cls):
        if _METRIC_KEY in f.metadata:
            name, unit = f.metadata[_METRIC_KEY]
            out.append((f.name, name or f.name, unit))
    return tuple(out)


@dataclass(frozen=True)
class MetricResult:
    """Base of the metric results.

    Subclasses declare the fields that are metrics with :func:`metric` (their unit and,
    where it is not the attribute's name, their metric name); :meth:`as_metrics` turns
    them, in field order, into ``{metric_name: (value, unit)}``.  The unit
    :data:`SIGNAL_UNIT` stands for the analysed signal's :attr:`unit`.
    """

    #: metric name -> why its value is nan (empty when every value is defined)
    reasons: dict[str, str] = field(default_factory=dict, kw_only=True)
    #: unit of the analysed signal, reported for metrics in signal units ("" if unknown)
    unit: str = field(default="", kw_only=True)

    @property
    def reason(self) -> str:
        """All reasons for nan values in one string ("" when there are none)."""
        return "; ".join(f"{name}: {why}" for name, why in self.reasons.items())

    def as_metrics(self, prefix: str = "") -> dict[str, tuple[float, str]]:
        """Metrics as ``{prefix + metric_name: (value, unit)}`` by metric name.

        Parameters
        ----------
        prefix : str, default ""
            Prepended to every name, e.g. ``"torque_"`` gives ``torque_noise_share_pct``.
        """
        return {
            prefix + name: (float(getattr(self, attr)), self.unit if unit == SIGNAL_UNIT else unit)
            for attr, name, unit in _metric_fields(type(self))
        }

    def reason_for(self, metric_name: str, prefix: str = "") -> str | None:
        """The reason a metric (named as in :meth:`as_metrics`) is nan, or None."""
        return self.reasons.get(metric_name.removeprefix(prefix))


def interp_time(t: np.ndarray, r: np.ndarray, k: int, level: float) -> float:
    """Time [s] at which the segment ``(t[k-1], r[k-1])``–``(t[k], r[k])`` reaches ``level``."""
    if k == 0:
        return float(t[0])
    r0, r1 = r[k - 1], r[k]
    if r1 == r0:
        return float(t[k])
    frac = (level - r0) / (r1 - r0)
    return float(t[k - 1] + np.clip(frac, 0.0, 1.0) * (t[k] - t[k - 1]))


def first_crossing(t: np.ndarray, r: np.ndarray, level: float) -> float:
    """First time [s] at which ``r`` reaches ``level`` from below, interpolated; nan if never."""
    above = np.flatnonzero(r >= level)
    if above.size == 0:
        return float("nan")
    return interp_time(t, r, int(above[0]), level)


def last_exit(t: np.ndarray, r: np.ndarray, band: float) -> tuple[float, int]:
    """Time [s] after which ``|r - 1| <= band`` holds for good, and the last index outside.

    The time is interpolated on the band edge between the last sample outside the
    band and the next one.  Returns ``(t[0], -1)`` when no sample is outside and
    ``(nan, len(r) - 1)`` when the last sample is outside.
    """
    outside = np.flatnonzero(np.abs(r - 1.0) > band)
    if outside.size == 0:
        return float(t[0]), -1
    k = int(outside[-1])
    if k == r.size - 1:
        return float("nan"), k
    edge = 1.0 + band if r[k] > 1.0 else 1.0 - band
    r0, r1 = r[k], r[k + 1]
    frac = (edge - r0) / (r1 - r0)
    return float(t[k] + np.clip(frac, 0.0, 1.0) * (t[k + 1] - t[k])), k
