"""The identification objective: how far the training criteria are from their bands.

Each training criterion at each seed adds its *distance* from its band, in band widths
(zero inside):

- two-sided band ``[low, high]`` (``approx``, ``between``): width = high − low; a value
  ``x`` above it is ``(x − high) / width`` away;
- one-sided band (``at_least``, ``at_most``, and ``less/greater_than_reference``, whose
  threshold is ``factor × the referenced metric`` at the same seed): width = |threshold|,
  or 1 in the metric's unit when the threshold is 0 -- the normaliser of the verdict margins
  of :mod:`hilqual.qualify.criteria`, so the distance is ``max(0, −margin)``;
- ``trend``: the largest step against the required direction over the largest |value|
  (``max(0, −margin)`` of :func:`~hilqual.qualify.criteria.evaluate_trend`).

A criterion that errs at a seed (NaN metric, a clipped sensor, a failed simulation) adds
:data:`PENALTY` = 1000 band widths, more than any miss a measured metric showed in practice
(the largest seen on this rig are tens of widths), so an optimiser never prefers breaking a
run to missing a band.

Health (H1) is scored on its own, not through the criteria: a run whose record fails H1
still has measured metrics, and they are scored by their values (the suite would turn them
into errors, :mod:`hilqual.suite.verdicts`; the objective must keep the gradient the values
carry).  When ``H1`` is a training figure, each training experiment (except an
``expected_unfit`` one, where the thesis's rig failed too) adds :data:`PENALTY` at every seed
where one of its runs fails H1.

Alongside the distance each term keeps the *reading* -- the measured value(s), the band's
offset and width -- from which :mod:`hilqual.identify.identifiability` builds residuals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

from hilqual.qualify.criteria import Verdict

__all__ = ["PENALTY", "Term", "distance", "reading", "training_terms", "objective_value",
           "HEALTH_FIGURE"]

#: what an erring criterion (or a failed H1 when H1 trains) adds at one seed [band widths]
PENALTY = 1000.0
HEALTH_FIGURE = "H1"


@dataclass
class Term:
    """One training criterion of one experiment over the training seeds.

    ``distances``, ``verdicts``, ``readings`` (measured values, a list: one for a point
    criterion, one per sweep point for a trend; ``None`` when not measured), ``offsets`` and
    ``widths`` are per seed.
    """

    name: str
    experiment: str
    figure: str
    metric: str
    distances: list[float] = field(default_factory=list)
    verdicts: list[str] = field(default_factory=list)
    readings: list[list[float] | None] = field(default_factory=list)
    offsets: list[float] = field(default_factory=list)
    widths: list[float] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"name": self.name, "experiment": self.experiment, "figure": self.figure,
                "metric": self.metric, "distances": self.distances, "verdicts": self.verdicts,
                "readings": self.readings, "offsets": self.offsets, "widths": self.widths}


def distance(band, verdict: Verdict) -> float:
    """The distance [band widths] of one verdict from its band (module docstring)."""
    if verdict.verdict == "error" or (verdict.verdict == "fail" and verdict.margin is None):
        return PENALTY
    if verdict.verdict == "pass":
        return 0.0
    return max(-float(verdict.margin) * band.widths_per_margin, 0.0)


def reading(band, verdict: Verdict) -> tuple[list[float] | None, float, float]:
    """(measured values or None, offset, width): the residual of a value ``x`` is
    ``(x − offset) / width``; the width is the band width of :func:`distance`
    (:meth:`residual_frame` of the band, :mod:`hilqual.qualify.criteria`)."""
    measured = verdict.measured
    if verdict.verdict == "error" or measured is None:
        values = None
    else:
        values = [float(v) for v in (measured if isinstance(measured, list) else [measured])]
        if any(not math.isfinite(v) for v in values):
            values = None
    frame = band.residual_frame(values, verdict.expected.get("reference_value"))
    if frame is None:
        return None, 0.0, 1.0
    return (values, *frame)


def _health_failed(outcome, seed: int) -> bool:
    return any(p.health is None or not p.health.passed for p in outcome.at_seed(seed))


def training_terms(outcomes, resolved: dict, training: Sequence[str],
                   seeds: Sequence[int], health_outcomes=None) -> list[Term]:
    """The terms of the objective.

    Parameters
    ----------
    outcomes : list of Outcome
        :func:`hilqual.suite.verdicts.evaluate_experiments` of the runs *without* their
        health (the metrics' own verdicts, see the module docstring).
    resolved : dict
        experiment id → its resolved criteria (in the order of ``Outcome.criteria``).
    training : the training figure ids.
    seeds : the training seeds.
    health_outcomes : dict, optional
        experiment id → Outcome of the runs *with* their health; used when H1 trains.
    """
    training = set(training)
    terms: list[Term] = []
    for outcome in outcomes:
        exp = outcome.experiment
        names: dict[str, int] = {}
        carries = False
        for rc, result in zip(resolved[exp.id], outcome.criteria):
            if rc.figure not in training:
                continue
            carries = True
            base = f"{exp.id}:{rc.figure}:{rc.metric}"
            names[base] = names.get(base, 0) + 1
            term = Term(base if names[base] == 1 else f"{base}#{names[base]}", exp.id,
                        rc.figure, rc.metric)
            for _, verdict in result.seeds:
                values, offset, width = reading(rc.band, verdict)
                term.distances.append(distance(rc.band, verdict))
                term.verdicts.append(verdict.verdict)
                term.readings.append(values)
                term.offsets.append(offset)
                term.widths.append(width)
            terms.append(term)
        if (carries and HEALTH_FIGURE in training and exp.expected_unfit is None
                and health_outcomes is not None):
            term = Term(f"{exp.id}:{HEALTH_FIGURE}", exp.id, HEALTH_FIGURE,
                        "whole_record_health")
            for seed in seeds:
                failed = _health_failed(health_outcomes[exp.id], seed)
                term.distances.append(PENALTY if failed else 0.0)
                term.verdicts.append("fail" if failed else "pass")
                term.readings.append(None)
                term.offsets.append(0.0)
                term.widths.append(1.0)
            terms.append(term)
    return terms


def objective_value(terms: Sequence[Term]) -> float:
    """The sum of every term's distance over the seeds [band widths]."""
    return float(sum(sum(t.distances) for t in terms))
