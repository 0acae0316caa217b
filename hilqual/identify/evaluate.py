"""One evaluation of the objective, run where a worker runs it: a parameter vector → the score.

:func:`evaluate_candidate` is a plain function of two picklable values (an
:class:`IdentifyContext` shared by every evaluation and a :class:`Candidate`), so the sweep
executors (:mod:`hilqual.executors`: inline, a local process pool, Dask) run the very
same code.  It runs every training experiment at every sweep point and training seed through
the one run path (:func:`hilqual.suite.runner.run_experiment`), evaluates the criteria with
the suite's own verdict code (:func:`hilqual.suite.verdicts.evaluate_experiments`) and scores
them (:mod:`hilqual.identify.objective`).

**Controller tables are the nominal rig's** (``IdentifyContext.tables``), as in the sweeps
(:mod:`hilqual.sweep.task` explains why): a candidate is the same rig with other uncertain
values, whose controllers were calibrated on the rig as it was.  The suite, run on the
identified rig file, calibrates that file's own tables; the report's verdicts before and
after are the suite's (:mod:`hilqual.identify.compare`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hilqual.errors import HilqualError, failure_text
from hilqual.executors import per_run

__all__ = ["IdentifyContext", "Candidate", "Evaluation", "evaluate_candidate", "vector_key"]


def vector_key(z) -> str:
    """The store key of a unit-cube vector: its float64 bytes in hex (exact, order-free)."""
    return np.ascontiguousarray(np.asarray(z, dtype="<f8")).tobytes().hex()


@dataclass(frozen=True)
class IdentifyContext:
    """What every evaluation of one identification shares (sent with each task).

    Attributes
    ----------
    fingerprint : str  identifies what an evaluation's result depends on (store key)
    rig_path : str  the nominal rig file
    figures_path : str  the figures file the criteria come from
    sources : tuple of str  experiment files to run (training, and those they reference)
    training : tuple of str  training figure ids
    seeds : tuple of int  training seeds (added to each experiment's own seed)
    parameters : tuple of Parameter
    tables : the nominal rig's calibrated controller tables
    """

    fingerprint: str
    rig_path: str
    figures_path: str
    sources: tuple[str, ...]
    training: tuple[str, ...]
    seeds: tuple[int, ...]
    parameters: tuple
    tables: Any


@dataclass(frozen=True)
class Candidate:
    """A point of the unit cube to evaluate (``z[i]`` for ``parameters[i]``)."""

    z: tuple[float, ...]

    @property
    def key(self) -> str:
        return vector_key(self.z)


@dataclass
class Evaluation:
    """What one evaluation found (one row of the store).

    ``metrics``: experiment id → metric → per seed, a list over sweep points (None = NaN);
    ``health``: experiment id → per seed, ``"pass"`` or the first problem.
    """

    key: str
    z: list[float]
    values: dict[str, float]
    objective: float = math.nan
    terms: list[dict] = field(default_factory=list)
    metrics: dict[str, dict[str, list]] = field(default_factory=dict)
    health: dict[str, list[str]] = field(default_factory=dict)
    errors: list[str] = field(default_factory=list)
    wall_s: float = 0.0


def _shared(context: IdentifyContext) -> tuple:
    """(figures, nominal rig, experiments by source): loaded once per identification and
    process (:func:`hilqual.executors.per_run`)."""
    def load() -> tuple:
        from hilqual.catalogue.loader import load_experiment
        from hilqual.qualify.figures import load_figures
        from hilqual.rig import load_rig

        figures = load_figures(context.figures_path)
        return (figures, load_rig(context.rig_path),
                {s: load_experiment(s, figures=figures) for s in context.sources})

    return per_run(context.fingerprint, load)


def _run_points(experiment, source, figures, rig, overrides, context, perturbed):
    """Every sweep point × training seed of one experiment → TaskResults."""
    from hilqual.catalogue.loader import load_experiment, sweep_points
    from hilqual.suite.runner import TaskResult, run_experiment

    results = []
    for k, point in enumerate(sweep_points(experiment)):
        merged = {**overrides, **point}
        spec = load_experiment(source, figures=figures, overrides=merged) if merged else experiment
        point_rig = {key[4:]: v for key, v in point.items() if key.startswith("rig.")}
        run_rig = rig if not point_rig else perturbed(point_rig)
        quiet = "run"  # the point's quiet re-run, made at its first seed and shared
        for seed in context.seeds:
            result = TaskResult(experiment.id, k, seed)
            try:
                run = run_experiment(spec, run_rig, seed=int(spec.seed) + seed,
                                     tables=context.tables, quiet=quiet)
                quiet = run.quiet if run.quiet is not None else quiet
                result.metrics, result.health = run.metrics, run.health
            except (HilqualError, ArithmeticError, LookupError, RuntimeError, ValueError) as exc:
                # one odd candidate must not end the search: it scores as errors
                result.error = failure_text(exc)
            results.append(result)
    return results


def _metric_table(experiment, results, seeds) -> dict[str, list]:
    table: dict[str, list] = {}
    for spec in experiment.metrics:
        table[spec.name] = []
        for seed in seeds:
            row = []
            for r in sorted((r for r in results if r.run_seed == seed), key=lambda r: r.point):
                value = r.metrics[spec.name].value if spec.name in r.metrics else math.nan
                row.append(float(value) if np.isscalar(value) and math.isfinite(value) else None)
            table[spec.name].append(row)
    return table


def _health_table(results, seeds) -> list[str]:
    out = []
    for seed in seeds:
        text = "pass"
        for r in sorted((r for r in results if r.run_seed == seed), key=lambda r: r.point):
            if r.health is None:
                text = r.error or "not run"
                break
            if r.health.problems:
                problem = r.health.problems[0]
                text = f"{problem.check}: {problem.signal} {problem.reason}"
                break
        out.append(text)
    return out


def evaluate_candidate(context: IdentifyContext, candidate: Candidate) -> Evaluation:
    """Score one candidate.  A problem of this candidate's runs is scored, never raised."""
    import dataclasses

    from hilqual.catalogue.loader import resolve_criteria
    from hilqual.identify.objective import objective_value, training_terms
    from hilqual.identify.parameters import environment_overrides, split_overrides
    from hilqual.suite.verdicts import Outcome, evaluate_experiments

    start = time.perf_counter()
    parameters = context.parameters
    values = [p.from_unit(z) for p, z in zip(parameters, candidate.z)]
    evaluation = Evaluation(candidate.key, [float(z) for z in candidate.z],
                            {p.key: v for p, v in zip(parameters, values)})
    figures, nominal, experiments = _shared(context)
    rig_overrides, by_file = split_overrides(parameters, values)
    rig = nominal.with_overrides(rig_overrides)   # parses only the moved values

    def perturbed(extra: dict):
        return nominal.with_overrides({**rig_overrides, **extra})

    results, ordered = [], []
    for source in context.sources:
        experiment = experiments[source]
        overrides = environment_overrides(experiment, by_file)
        runs = _run_points(experiment, source, figures, rig, overrides, context, perturbed)
        results += runs
        ordered.append(experiment)
        evaluation.metrics[experiment.id] = _metric_table(experiment, runs, context.seeds)
        evaluation.health[experiment.id] = _health_table(runs, context.seeds)
        evaluation.errors += [f"{experiment.id}: {r.error}" for r in runs if r.error]
    # the metrics' own verdicts: health is scored apart (hilqual.identify.objective)
    bare = [dataclasses.replace(r, health=None) for r in results]
    outcomes = evaluate_experiments(ordered, bare, figures, seeds=context.seeds)
    healthy = {e.id: Outcome(e, [r for r in results if r.experiment_id == e.id],
                             seeds=context.seeds) for e in ordered}
    resolved = {e.id: resolve_criteria(e, figures) for e in ordered}
    terms = training_terms(outcomes, resolved, context.training, context.seeds, healthy)
    evaluation.terms = [t.to_dict() for t in terms]
    evaluation.objective = objective_value(terms)
    evaluation.wall_s = time.perf_counter() - start
    return evaluation
