"""Verdicts of a run: the figures' checks applied to what each experiment measured, per seed.

A criterion of an experiment resolves (``resolve_criteria``) to one check per figure check
on its metric, evaluated at every seed of the run (the requirement rows' rule: "it passes
only when it passes at every seed"):

- a ``trend`` check across the sweep points (:func:`evaluate_trend`),
- a check with ``at`` at one sweep point (:func:`evaluate_at`),
- a ``less/greater_than_reference`` check against the metric of the experiment that carries
  the referenced figure, at the same seed,
- any other check on each sweep point (the worst verdict is kept).

The combined verdict passes when every seed passes, errs when a seed errs, fails otherwise;
``k/n`` says at how many seeds it passed.

**Whole-record health (H1)** is checked on every run: on the record, and -- where the rig can
run quiet -- its limit cycles on the sweep point's quiet re-run, which every seed shares
(:func:`hilqual.suite.quiet.attach_quiet`).  When it fails, every verdict of that experiment
at that seed becomes an error naming what failed and when ("limit cycle: ...", "oscillating:
...", "clipped: ...", "saturated: ..."), unless the experiment is ``expected_unfit`` (the
thesis's own rig failed there): its metrics then describe the failure the thesis saw.

**Provenance**: ``configuration`` (a rig-file value read back: ``rig_parameter`` metrics),
``fitted`` (a rig or environment value was chosen with this figure: ``fitted_to`` in the
files), ``predicted`` otherwise.

**The gate** counts the *required* verdicts -- kind ``requirement`` (K3, Q1, Q2) and H1 of
every experiment, plus every fidelity verdict with ``strict`` -- that fail or err.  At an
``expected_unfit`` experiment a requirement's failure is an expected ``xfail`` (not counted)
and a pass an unexpected ``xpass`` (counted).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from hilqual.catalogue.loader import ResolvedCriterion, resolve_criteria
from hilqual.catalogue.schema import Experiment
from hilqual.metrics.health import CHECK_LABELS, DecayCheck, HealthProblem
from hilqual.qualify.criteria import (
    GreaterThanReference,
    LessThanReference,
    Trend,
    Verdict,
    check_regression,
    evaluate,
    evaluate_at,
    evaluate_trend,
)
from hilqual.qualify.figures import FigureTable
from hilqual.suite.quiet import attach_quiet
from hilqual.suite.runner import TaskResult
from hilqual.units import parse_any_quantity

__all__ = ["Outcome", "CriterionResult", "HealthResult", "evaluate_experiments", "is_required",
           "under_health", "combine_seeds", "health_text",
           "find_regressions", "gate_failures", "required_verdicts", "HEALTH_LABELS", "HEALTH_FIGURE"]

_ORDER = {"pass": 0, "fail": 1, "error": 2}
#: the figure id of the whole-record health requirement
HEALTH_FIGURE = "H1"
#: what a failed health check turns a verdict into
HEALTH_LABELS = CHECK_LABELS


@dataclass
class CriterionResult:
    """One criterion of one experiment over every seed of the run.

    Attributes
    ----------
    verdict : Verdict
        Combined over the seeds (``measured`` at the first seed).
    seeds : list of (seed, Verdict)
    provenance : str  predicted | fitted | configuration | user
    fitted_by : tuple of str  the rig/environment keys chosen with this figure
    required : bool  the gate depends on it
    outcome : str  pass | fail | error | xfail | xpass
    """

    verdict: Verdict
    seeds: list[tuple[int, Verdict]]
    provenance: str
    fitted_by: tuple[str, ...] = ()
    required: bool = False
    outcome: str = ""

    @property
    def counted(self) -> bool:
        """Fails the gate: a required verdict that fails, errs, or passes unexpectedly."""
        return self.required and self.outcome in ("fail", "error", "xpass")

    @property
    def passed_seeds(self) -> str:
        return f"{sum(v.verdict == 'pass' for _, v in self.seeds)}/{len(self.seeds)}"


@dataclass
class HealthResult:
    """H1 of one experiment over its runs (every sweep point, every seed)."""

    verdict: str
    outcome: str
    reason: str
    problems: list[tuple[int, int, HealthProblem]] = field(default_factory=list)
    runs: list[tuple[int, int, str]] = field(default_factory=list)
    decay: list[tuple[int, int, DecayCheck]] = field(default_factory=list)

    @property
    def counted(self) -> bool:
        return self.outcome in ("fail", "error", "xpass")


@dataclass
class Outcome:
    """One experiment of the run: its spec, its task results, health and criteria."""

    experiment: Experiment
    points: list[TaskResult]
    verdicts: list[Verdict] = field(default_factory=list)
    criteria: list[CriterionResult] = field(default_factory=list)
    health: HealthResult | None = None
    seeds: tuple[int, ...] = (0,)
    quiet: list[TaskResult] = field(default_factory=list)

    def at_seed(self, seed: int) -> list[TaskResult]:
        return sorted((p for p in self.points if p.run_seed == seed), key=lambda p: p.point)

    @property
    def error(self) -> str | None:
        errors = [p.error for p in self.points if p.error]
        return errors[0] if errors else None

    @property
    def status(self) -> str:
        if self.error:
            return "error"
        worst = max((_ORDER[v.verdict] for v in self.verdicts), default=0)
        if self.health is not None and self.health.counted:
            worst = max(worst, 1)
        return {0: "pass", 1: "fail", 2: "error"}[worst]

    def values(self, metric: str, seed: int | None = None) -> list[float]:
        seed = self.seeds[0] if seed is None else seed
        return [p.metrics[metric].value if metric in p.metrics else math.nan
                for p in self.at_seed(seed)]

    def reason(self, metric: str, seed: int | None = None) -> str:
        seed = self.seeds[0] if seed is None else seed
        for p in self.at_seed(seed):
            if p.error:
                return p.error
            if metric in p.metrics and p.metrics[metric].reason:
                return p.metrics[metric].reason
        return ""


def _sweep_values(experiment: Experiment, key: str) -> list[float]:
    raw = experiment.sweep.get(key)
    if raw is None:
        return []
    return [float(parse_any_quantity(v)[0]) if isinstance(v, str) else float(v) for v in raw]


def _reference_value(band, outcomes: Mapping[str, Outcome], seed: int) -> float | None:
    figure, metric = band.figure, band.metric
    candidates = [o for o in outcomes.values() if figure in o.experiment.figures
                  and any(m.name == metric for m in o.experiment.metrics)]
    candidates.sort(key=lambda o: not o.experiment.id.startswith(figure + "-"))
    if not candidates:
        return None
    values = candidates[0].values(metric, seed)
    return values[0] if values else None


def _seed_verdict(rc: ResolvedCriterion, outcome: Outcome, outcomes: Mapping[str, Outcome],
                  seed: int) -> Verdict:
    exp, band = outcome.experiment, rc.band
    values, reason = outcome.values(rc.metric, seed), outcome.reason(rc.metric, seed)
    common = {"figure": rc.figure, "metric": rc.metric, "kind": rc.kind, "reason": reason}
    if isinstance(band, Trend):
        return evaluate_trend(band, _sweep_values(exp, band.along), values, **common)
    if rc.check.at is not None:
        return evaluate_at(band, _sweep_values(exp, rc.check.at.key), values,
                           rc.check.at.si_value(), **common)
    reference = None
    if isinstance(band, (LessThanReference, GreaterThanReference)):
        reference = _reference_value(band, outcomes, seed)
    verdicts = [evaluate(band, v, reference_value=reference, **common) for v in values]
    if not verdicts:
        return Verdict(rc.figure, rc.metric, rc.kind, band.expected(), None, "error",
                       reason or "no run of this experiment at this seed")
    return max(verdicts, key=lambda v: _ORDER[v.verdict])


def _points_used(rc: ResolvedCriterion, experiment: Experiment) -> list[int] | None:
    """Sweep points a criterion reads (None: every point)."""
    if rc.check.at is None or isinstance(rc.band, Trend):
        return None
    xs = _sweep_values(experiment, rc.check.at.key)
    target = rc.check.at.si_value()
    hits = [k for k, x in enumerate(xs) if math.isclose(x, target, rel_tol=1e-9)]
    return hits or None


def health_text(problem: HealthProblem) -> str:
    """'unstable: pressure_a_pa does not decay ... (t = 6.00-8.00 s)'."""
    return (f"{HEALTH_LABELS.get(problem.check, problem.check)}: {problem.signal} "
            f"{problem.reason} (t = {problem.t_start_s:.2f}-{problem.t_end_s:.2f} s)")


def under_health(verdict: Verdict, problem: HealthProblem | None, *, unfit: bool) -> Verdict:
    """H1 over a band's verdict at one run, the one rule every study applies: the verdict of an
    unhealthy run is an error naming its first health problem ("limit cycle: ..."), unless the
    experiment is ``expected_unfit`` (its metrics then describe the failure the thesis saw)."""
    if problem is None or unfit:
        return verdict
    return Verdict(verdict.figure, verdict.metric, verdict.kind, verdict.expected,
                   verdict.measured, "error", health_text(problem), None)


def _unhealthy(outcome: Outcome, seed: int, points: list[int] | None) -> HealthProblem | None:
    """The first health problem of the runs a criterion reads at ``seed``, or None."""
    for p in outcome.at_seed(seed):
        if (points is None or p.point in points) and p.health is not None and p.health.problems:
            return p.health.problems[0]
    return None


def combine_seeds(seeds: list[tuple[int, Verdict]]) -> Verdict:
    """The one seed rule every study applies: pass when every seed passes; error when one
    errs; else fail (the first seed's value); ``seeds`` = [(seed, verdict)]."""
    first = seeds[0][1]
    worst = max((v for _, v in seeds), key=lambda v: _ORDER[v.verdict])
    margins = [v.margin for _, v in seeds if v.margin is not None]
    verdict = worst.verdict
    reason = first.reason if verdict == first.verdict else worst.reason
    if len(seeds) > 1 and verdict != "pass":
        bad = [str(s) for s, v in seeds if v.verdict != "pass"]
        reason = f"seed {', '.join(bad)}: {reason}"
    return Verdict(first.figure, first.metric, first.kind, first.expected, first.measured,
                   verdict, reason, min(margins) if margins else None)


def _provenance(rc: ResolvedCriterion, experiment: Experiment,
                fitted: Mapping[str, tuple[str, ...]]) -> tuple[str, tuple[str, ...]]:
    if rc.kind == "user":  # the user's own criterion, written in the experiment
        return "user", ()
    if experiment.metric(rc.metric).kind == "rig_parameter":
        return "configuration", ()
    keys = fitted.get(rc.figure, ())
    return ("fitted", keys) if keys else ("predicted", ())


def _required_outcome(verdict: str, required: bool, unfit: bool, kind: str) -> str:
    if not required:
        return verdict
    if unfit and kind == "requirement":
        return "xpass" if verdict == "pass" else "xfail"
    return verdict


def _health(outcome: Outcome) -> HealthResult:
    unfit = outcome.experiment.expected_unfit is not None
    problems, runs, decay = [], [], []
    errored = False
    for p in sorted(outcome.points, key=lambda p: (p.run_seed, p.point)):
        if p.health is None:
            errored = True
            runs.append((p.run_seed, p.point, "error"))
            continue
        runs.append((p.run_seed, p.point, "pass" if p.health.passed else "fail"))
        problems += [(p.run_seed, p.point, problem) for problem in p.health.problems]
        decay += [(p.run_seed, p.point, check) for check in p.health.decay]
    if errored:
        verdict, reason = "error", outcome.error or "not run"
    elif problems:
        verdict, reason = "fail", health_text(problems[0][2])
    else:
        verdict, reason = "pass", "every oscillation decays, no saturation, no clipped sensor, no NaN"
    if unfit and verdict != "error":
        result = "xpass" if verdict == "pass" else "xfail"
    else:
        result = verdict
    return HealthResult(verdict, result, reason, problems, runs, decay)


def evaluate_experiments(experiments: Sequence[Experiment], results: Sequence[TaskResult],
                         figures: FigureTable, *, seeds: Sequence[int] = (0,),
                         fitted: Mapping[str, Mapping[str, tuple[str, ...]]] | None = None,
                         strict: bool = False) -> list[Outcome]:
    """Group task results by experiment (catalogue order) and evaluate every criterion.

    ``fitted`` maps an experiment id to {figure: keys chosen with it} (rig and environment).
    """
    seeds = tuple(seeds)
    quiet = [r for r in results if r.quiet]
    results = attach_quiet(results)
    outcomes: dict[str, Outcome] = {}
    for exp in experiments:
        points = [r for r in results if r.experiment_id == exp.id]
        outcomes[exp.id] = Outcome(exp, points, seeds=seeds,
                                   quiet=[r for r in quiet if r.experiment_id == exp.id])
    for outcome in outcomes.values():
        exp = outcome.experiment
        unfit = exp.expected_unfit is not None
        outcome.health = _health(outcome)
        for rc in resolve_criteria(exp, figures):
            used = _points_used(rc, exp)
            per_seed = []
            for seed in seeds:
                verdict = _seed_verdict(rc, outcome, outcomes, seed)
                per_seed.append((seed, under_health(verdict, _unhealthy(outcome, seed, used),
                                                    unfit=unfit)))
            combined = combine_seeds(per_seed)
            provenance, keys = _provenance(rc, exp, (fitted or {}).get(exp.id, {}))
            required = is_required(combined, strict)
            outcome.criteria.append(CriterionResult(
                combined, per_seed, provenance, keys, required,
                _required_outcome(combined.verdict, required, unfit, rc.kind)))
        outcome.verdicts = [c.verdict for c in outcome.criteria]
    return list(outcomes.values())


def is_required(verdict: Verdict | Mapping[str, Any], strict: bool = False) -> bool:
    """A verdict the gate depends on: a requirement, a user's own criterion (a lab's
    acceptance test), or any fidelity check when strict."""
    kind = verdict["kind"] if isinstance(verdict, Mapping) else verdict.kind
    return kind in ("requirement", "user") or (strict and kind == "fidelity")


def required_verdicts(outcomes: Sequence[Outcome]) -> list[dict]:
    """Every verdict the gate depends on (required criteria and H1 of every experiment), with
    ``counted``: it fails the gate (fails, errs or passes unexpectedly)."""
    found = []
    for o in outcomes:
        items = [(c.verdict.figure, c.verdict.metric, c.outcome, c.counted, c.verdict.measured,
                  c.verdict.expected, c.passed_seeds, c.verdict.reason)
                 for c in o.criteria if c.required]
        h = o.health
        if h is not None:
            healthy = sum(v == "pass" for _, _, v in h.runs)
            items.append((HEALTH_FIGURE, "whole_record_health", h.outcome, h.counted, None,
                          {"health": "all hold"}, f"{healthy}/{len(h.runs)}", h.reason))
        for figure, metric, outcome, counted, measured, expected, seeds, reason in items:
            found.append({"experiment": o.experiment.id, "figure": figure, "metric": metric,
                          "outcome": outcome, "counted": counted, "measured": measured,
                          "expected": expected, "passed_seeds": seeds, "reason": reason})
    return found


def gate_failures(outcomes: Sequence[Outcome]) -> list[dict]:
    """The verdicts the gate counts: required criteria and H1 that fail, err or pass unexpectedly."""
    return [item for item in required_verdicts(outcomes) if item["counted"]]


def _rules(outcome: Outcome, figures: FigureTable) -> dict[str, Any]:
    rules = {}
    for rc in resolve_criteria(outcome.experiment, figures):
        if rc.check.regression is not None:  # a user's own criterion carries no rule
            rules.setdefault(rc.metric, rc.check.regression)
    return rules


def find_regressions(outcomes: Sequence[Outcome], baseline: Mapping[tuple, float],
                     figures: FigureTable) -> list[dict]:
    """Metrics that moved beyond their regression tolerance in the bad direction.

    ``baseline`` maps (experiment id, point, seed, metric) to the baseline run's value.
    Metrics without a figure check carry no tolerance and are not compared.
    """
    found = []
    for outcome in outcomes:
        for metric, rule in _rules(outcome, figures).items():
            for seed in outcome.seeds:
                for point, value in enumerate(outcome.values(metric, seed)):
                    key = (outcome.experiment.id, point, seed, metric)
                    if key not in baseline:
                        continue
                    result = check_regression(value, baseline[key], tolerance=rule.tolerance,
                                              direction=rule.direction, absolute=rule.absolute)
                    if result.regressed:
                        found.append({"experiment": outcome.experiment.id, "point": point,
                                      "seed": seed, "metric": metric, "baseline": baseline[key],
                                      "current": None if math.isnan(value) else value,
                                      "allowed": result.allowed, "direction": rule.direction,
                                      "reason": result.reason})
    return found
