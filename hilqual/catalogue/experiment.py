"""One experiment file as a model: the top-level keys and its sections, validated.

:class:`Experiment` holds the top-level keys (id, title, figures, rig, duration [s], seed,
notes, expected_unfit, sweep) and the section models of :mod:`hilqual.catalogue.sections`,
:mod:`hilqual.catalogue.metric_specs` and :mod:`hilqual.catalogue.baseline`; every value with
a unit is an SI float.  What one section cannot see alone (a port in environment mode needs an
``[environment]``, a criterion's metric must exist) is checked by
:func:`hilqual.catalogue.consistency.consistency_problems`.  The keys are listed in
:mod:`hilqual.catalogue.schema`.
"""

from __future__ import annotations

import re
from typing import Any, Mapping

from pydantic import Field, PrivateAttr, field_validator

from hilqual.catalogue._model import Model, si
from hilqual.catalogue.baseline import TraceBaseline
from hilqual.catalogue.metric_specs import CriterionSpec, MetricSpec
from hilqual.catalogue.sections import Bench, Environment, Ports, Setup, Valve
from hilqual.limits import MAX_SEED

__all__ = ["Experiment", "MAX_DURATION_S"]

_ID_RE = re.compile(r"([A-Z][0-9]{1,2})-[a-z0-9]+(?:-[a-z0-9]+)*")   # always fullmatch
#: The longest experiment [s]: twice the thesis's 10-minute run (p. 60, R15).  A trace is
#: 1 kHz × ~35 float columns, so 1200 s is ≈ 340 MB in memory per run (and per worker).
MAX_DURATION_S = 1200.0


def _positive_time(value: Any) -> float:
    seconds = si(value, "[time]")
    if seconds <= 0:
        raise ValueError(f"duration {value!r} must be positive")
    if seconds > MAX_DURATION_S:
        raise ValueError(f"duration {value!r} is longer than {MAX_DURATION_S:g} s (20 min, "
                         "twice the thesis's 10-minute run, p. 60): a 1 kHz trace that long "
                         "does not fit in memory")
    return seconds


class Experiment(Model):
    """One catalogue entry, validated; SI floats inside (the keys:
    :mod:`hilqual.catalogue.schema`)."""

    id: str
    title: str = Field(min_length=1)
    figures: tuple[str, ...] = ()
    rig: str = "gatech-2005"
    duration: float
    seed: int = Field(default=0, ge=0, le=MAX_SEED)
    notes: str = ""
    expected_unfit: str | None = Field(default=None, min_length=1)
    setup: Setup = Field(default_factory=Setup)
    ports: Ports
    valve: Valve = Field(default_factory=Valve)
    environment: Environment | None = None
    bench: Bench | None = None
    metrics: tuple[MetricSpec, ...] = Field(min_length=1)
    criteria: tuple[CriterionSpec, ...] = ()
    sweep: Mapping[str, tuple[Any, ...]] = Field(default_factory=dict)
    trace_baseline: TraceBaseline = Field(default_factory=TraceBaseline)

    _source: Any = PrivateAttr(default=None)
    _rig_path: Any = PrivateAttr(default=None)

    @field_validator("seed", mode="before")
    @classmethod
    def _seed(cls, value):
        if isinstance(value, bool):
            raise ValueError(f"seed must be a whole number (0 to {MAX_SEED}), got {value!r}")
        return value

    @field_validator("id")
    @classmethod
    def _id(cls, value: str) -> str:
        if not _ID_RE.fullmatch(value):
            raise ValueError(f"id {value!r} must begin with a figure id and a dash, then "
                             "lower-case words joined by dashes, e.g. 'S1-speed-chirp'")
        return value

    _duration = field_validator("duration", mode="before")(
        classmethod(lambda cls, v: _positive_time(v))
    )

    @field_validator("sweep", mode="before")
    @classmethod
    def _sweep_lists(cls, value: Any):
        if not isinstance(value, dict):
            raise ValueError("sweep is a table: dotted key -> list of values")
        for key, values in value.items():
            if not isinstance(values, list) or not values:
                raise ValueError(f"sweep {key!r} needs a non-empty list of values")
        return {key: tuple(values) for key, values in value.items()}

    @property
    def figure_prefix(self) -> str:
        """The figure id the experiment's id begins with (``"S1"`` of ``"S1-speed-chirp"``)."""
        return _ID_RE.fullmatch(self.id).group(1)

    @property
    def source(self):
        """The file the experiment was loaded from (set by the loader)."""
        return self._source

    @property
    def rig_path(self):
        """The resolved rig file (set by the loader)."""
        return self._rig_path

    def metric(self, name: str) -> MetricSpec:
        """This experiment's metric spec called ``name``."""
        for spec in self.metrics:
            if spec.name == name:
                return spec
        raise KeyError(name)

    def change_times(self) -> tuple[float, ...]:
        """Every time a command of the experiment changes [s], sorted (port references,
        valve command, switches; an environment's references are not commands)."""
        return tuple(sorted({t for spec in self.signals().values() for t in spec.change_times()}))

    def signals(self) -> dict[str, Any]:
        """Every signal spec of the experiment by dotted key."""
        found = {f"ports.{p}.reference": getattr(self.ports, p).reference
                 for p in ("a", "b") if hasattr(getattr(self.ports, p), "reference")}
        found["valve.command"] = self.valve.command
        if not isinstance(self.setup.pulse_compensation, bool):
            found["setup.pulse_compensation"] = self.setup.pulse_compensation
        return found
