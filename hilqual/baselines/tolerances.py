"""What a trace baseline compares and how closely: the defaults, in one place, and an
experiment's ``[trace_baseline]`` resolved against them (:mod:`hilqual.catalogue.baseline`).

Defaults:

- *signals*: the measured pressures and speeds of both ports -- what the controllers read
  (``pressure_x_pa``, ``speed_meas_x_rad_s``); a default column the rig does not write (the
  servo-valve rig has no motor speeds) is left out, a named one is reported missing;
- *time tolerance* 10 ms: the tube's half-width, about the rig's own command-to-response
  latency (the 9 ms from a full-torque command to a detected speed change, thesis Fig. 37,
  figure R5);
- *value tolerance*: the tube's half-height, 1 % of the approved trace's range (CSV-compare's
  relative form: a share of the reference's ``max - min``), and at least 5 psi for a pressure
  and 0.001 normalized (0.3 rpm) for a speed, so that a signal held flat (a port held at
  zero speed) is not compared to the last digit.

A stored trace keeps a column as float32 when float32's rounding of it is at most
:data:`FLOAT32_SHARE` of its value tolerance: far below what the tube can see.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from hilqual.columns import column_unit
from hilqual.units import normalized_to_rad_s, psi_to_pa

__all__ = ["DEFAULT_SIGNALS", "DEFAULT_TIME_TOLERANCE_S", "DEFAULT_RELATIVE_TOLERANCE",
           "DEFAULT_FLOORS", "FLOAT32_SHARE", "BaselineSpec", "baseline_spec", "default_spec",
           "fits_float32"]

DEFAULT_SIGNALS = ("pressure_a_pa", "pressure_b_pa", "speed_meas_a_rad_s", "speed_meas_b_rad_s")
DEFAULT_TIME_TOLERANCE_S = 0.010
DEFAULT_RELATIVE_TOLERANCE = 0.01
#: the smallest value tolerance of a signal by its SI unit [SI]
DEFAULT_FLOORS = {"Pa": psi_to_pa(5.0), "rad/s": normalized_to_rad_s(0.001)}
#: float32 is kept where its rounding is at most this share of the value tolerance [1]
FLOAT32_SHARE = 1e-3


def _unit(signal: str) -> str:
    try:
        return column_unit(signal)
    except ValueError:
        return ""


@dataclass(frozen=True)
class BaselineSpec:
    """The resolved ``[trace_baseline]`` of one experiment.

    ``named``: the signals were named in the file (a missing column is reported) rather than
    the defaults (a column the rig does not write is left out); ``floors``: the value
    tolerance's lower bound per signal [SI] where the file gives one.
    """

    signals: tuple[str, ...]
    named: bool
    time_tolerance_s: float
    relative_tolerance: float
    floors: Mapping[str, float] = field(default_factory=dict)

    def floor(self, signal: str) -> float:
        """The smallest value tolerance of ``signal`` [SI]."""
        if signal in self.floors:
            return float(self.floors[signal])
        return float(DEFAULT_FLOORS.get(_unit(signal), 0.0))

    def value_tolerance(self, signal: str, reference: np.ndarray) -> float:
        """The tube's half-height for ``signal`` around ``reference`` [SI]: the relative
        tolerance of its range, at least the floor."""
        values = np.asarray(reference, dtype=float)
        values = values[np.isfinite(values)]
        span = float(np.ptp(values)) if values.size else 0.0
        return max(self.floor(signal), self.relative_tolerance * span)

    def to_dict(self) -> dict:
        """As results.json records it (``trace_baseline`` of an experiment entry)."""
        return {"signals": list(self.signals), "named": self.named,
                "time_tolerance_s": self.time_tolerance_s,
                "relative_tolerance": self.relative_tolerance,
                "value_tolerance_floor": {s: self.floor(s) for s in self.signals},
                "units": {s: _unit(s) for s in self.signals}}

    @classmethod
    def from_dict(cls, entry: Mapping) -> "BaselineSpec":
        """The spec a results.json recorded (:meth:`to_dict`)."""
        return cls(tuple(entry["signals"]), bool(entry.get("named", True)),
                   float(entry["time_tolerance_s"]), float(entry["relative_tolerance"]),
                   dict(entry.get("value_tolerance_floor") or {}))


def default_spec() -> BaselineSpec:
    """The defaults alone (an experiment without ``[trace_baseline]``)."""
    return BaselineSpec(DEFAULT_SIGNALS, False, DEFAULT_TIME_TOLERANCE_S,
                        DEFAULT_RELATIVE_TOLERANCE, {})


def baseline_spec(experiment) -> BaselineSpec:
    """An experiment's ``[trace_baseline]`` with the defaults filled in."""
    given = experiment.trace_baseline
    return BaselineSpec(
        tuple(DEFAULT_SIGNALS if given.signals is None else given.signals),
        given.signals is not None,
        DEFAULT_TIME_TOLERANCE_S if given.time_tolerance is None else given.time_tolerance,
        DEFAULT_RELATIVE_TOLERANCE if given.relative_tolerance is None
        else given.relative_tolerance,
        dict(given.value_tolerance))


def fits_float32(values: np.ndarray, tolerance: float) -> bool:
    """float32 rounds ``values`` by at most :data:`FLOAT32_SHARE` of ``tolerance``."""
    values = np.asarray(values, dtype=float)
    finite = np.isfinite(values)
    with np.errstate(over="ignore", invalid="ignore"):
        rounded = values.astype(np.float32).astype(float)
    if not np.array_equal(np.isfinite(rounded), finite):
        return False   # beyond float32's range
    error = np.abs(rounded[finite] - values[finite])
    return bool(error.size == 0 or error.max() <= FLOAT32_SHARE * tolerance)
