"""The metric kinds of the catalogue, in one table: each kind's name, options model, the
function that measures it from a trace, whether its value is converted from SI, and the time
ranges it reads.

:data:`METRIC_KINDS` is the registry every layer reads: the catalogue validates a
``[[metrics]] kind`` and its ``options`` against it (:func:`parse_options`), the measuring
layer (:mod:`hilqual.qualify.measure`) calls its :attr:`MetricKind.measure` and converts the
SI result into the unit of the metric name's suffix unless the kind is already in it
(:attr:`MetricKind.converts`), and the clipping check reads the time ranges it names
(:attr:`MetricKind.reads`).  A new kind is its options model (:mod:`hilqual.qualify.options`),
its function (one of the family modules: :mod:`.signals`, :mod:`.levels`, :mod:`.rig`) and
one entry in :data:`METRIC_KINDS`.

Every value is computed by :mod:`hilqual.metrics`; a kind's function only picks the trace
columns and the window a spec names and reads its typed options.  A value that cannot be
measured raises :class:`~.context.Missing` with the reason (its criterion becomes an
``error``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

from pydantic import ValidationError

from hilqual.errors import did_you_mean
from hilqual.qualify import options as o
from hilqual.qualify.kinds import levels, rig, signals
from hilqual.qualify.kinds.context import (Context, Missing, Spec, Value, peak_reads,
                                           steady_state_reads, step_reads, window)

__all__ = ["MetricKind", "METRIC_KINDS", "Context", "Missing", "Value", "parse_options",
           "option_problem"]


@dataclass(frozen=True)
class MetricKind:
    """One metric kind.

    Attributes
    ----------
    name : str  as written in ``[[metrics]] kind``
    options : type  its options model (:mod:`hilqual.qualify.options`)
    measure : callable  ``(spec, Context) -> float | Value`` (raises :class:`Missing`)
    converts : bool  the value is in SI and is converted to the metric name's unit
    reads : callable  ``(spec, Context) -> [(start, end), ...]``: the time ranges it reads [s]
    """

    name: str
    options: type
    measure: Callable[[Spec, Context], Any]
    converts: bool = True
    reads: Callable[[Spec, Context], list[tuple[float, float]]] = window


#: every metric kind, by name (the catalogue's one table of them)
METRIC_KINDS: Mapping[str, MetricKind] = {kind.name: kind for kind in (
    MetricKind("step", o.StepOptions, signals.step, reads=step_reads),
    MetricKind("chirp", o.ChirpOptions, signals.chirp),
    MetricKind("effort", o.EffortOptions, signals.effort),
    MetricKind("delay", o.DelayOptions, signals.delay),
    MetricKind("oscillation", o.OscillationOptions, signals.oscillation),
    MetricKind("noise", o.NoiseOptions, signals.noise),
    MetricKind("spectrum", o.SpectrumOptions, signals.spectrum),
    MetricKind("tracking", o.TrackingOptions, signals.tracking),
    MetricKind("peak", o.PeakOptions, levels.peak, reads=peak_reads),
    MetricKind("min", o.MinOptions, levels.minimum),
    MetricKind("mean", o.MeanOptions, levels.mean),
    MetricKind("slope", o.SlopeOptions, levels.slope),
    MetricKind("steady_state", o.SteadyStateOptions, levels.steady_state,
               reads=steady_state_reads),
    MetricKind("compare_reference", o.CompareReferenceOptions, rig.compare_reference),
    MetricKind("rig_parameter", o.RigParameterOptions, rig.rig_parameter, converts=False),
    MetricKind("emulation", o.EmulationOptions, rig.emulation, converts=False),
)}


def option_problem(kind: str, error: dict) -> tuple[str, str]:
    """(option key, problem) of one pydantic error on a kind's options, with a "did you mean"."""
    loc = [str(p) for p in error.get("loc", ())]
    key = loc[0] if loc else ""
    message = error["msg"].removeprefix("Value error, ")
    if error["type"] == "extra_forbidden":
        known = sorted(METRIC_KINDS[kind].options.model_fields)
        hint = did_you_mean(key, known)
        hint += " " if hint else ""
        message = f"unknown option {key!r} of a {kind} metric; {hint}options: {', '.join(known)}"
    elif not key:
        message = f"metric kind {kind!r} {message}"
    return key, message


def parse_options(kind: str, options: Mapping[str, Any]):
    """The typed options of a metric of ``kind``.

    Raises
    ------
    ValueError
        An unknown kind (with a "did you mean"), or ``"options.<key>: <problem>"`` for the
        first bad option (an unknown key with a "did you mean").
    """
    if kind not in METRIC_KINDS:
        hint = did_you_mean(kind, METRIC_KINDS)
        hint += " " if hint else ""
        raise ValueError(f"unknown metric kind {kind!r}; {hint}kinds: {', '.join(METRIC_KINDS)}")
    try:
        return METRIC_KINDS[kind].options.model_validate(dict(options))
    except ValidationError as exc:
        key, message = option_problem(kind, exc.errors()[0])
        raise ValueError(f"options.{key}: {message}" if key else f"options: {message}") from None
