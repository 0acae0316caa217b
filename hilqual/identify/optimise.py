"""The search: CMA-ES (``cma``) or scipy's differential evolution in the unit cube.

Both optimisers ask for a generation of candidates at a time; :class:`BatchEvaluator` answers
from the store what was evaluated before (same fingerprint, same vector: an interrupted or
extended run) and runs the rest as a study (:func:`hilqual.suite.study.run_study`) on an
executor (:mod:`hilqual.executors`), writing each evaluation as it finishes.  The optimisers are
deterministic for a seed: CMA-ES draws its normal numbers from its own
``numpy.random.Generator`` (never the global one), differential evolution takes the seed as its
``rng``; both are told the objective values in the order they asked, whatever order the workers
finish in, so an inline run, a local pool and a Dask cluster follow the same path bit for bit.

The budget counts the evaluations the optimiser asks for (computed or found in the store),
so a resumed run takes the very path of an uninterrupted one.  CMA-ES stops at the first
generation that would exceed the budget, or at its own termination criteria (e.g. ``tolfun``:
every candidate of recent generations inside every band); differential evolution runs
``budget // population`` generations (its ``tol = atol = 0`` stop it only when the whole
population scores the same).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from hilqual.identify import store
from hilqual.identify.evaluate import Candidate, Evaluation, evaluate_candidate, vector_key
from hilqual.suite.study import Study, run_study

__all__ = ["BatchEvaluator", "SearchResult", "cma_search", "de_search", "cma_popsize",
           "de_population"]


@dataclass
class BatchEvaluator:
    """Evaluate batches of unit-cube vectors through an executor, reusing the store.

    ``progress(computed, reused)`` is called after each evaluation that finishes or is found.
    """

    executor: object
    context: object
    connection: object
    progress: Callable[[int, int], None] | None = None
    computed: int = 0
    reused: int = 0
    evaluations: dict[str, Evaluation] = field(default_factory=dict)
    history: list[dict] = field(default_factory=list)

    def evaluate(self, vectors: Sequence[Sequence[float]], label: str) -> list[Evaluation]:
        """The evaluations of ``vectors`` (in their order); ``label`` names the batch in the
        history (``"generation 3"``, ``"identifiability"``)."""
        rows = [tuple(float(v) for v in z) for z in vectors]
        keys = [vector_key(z) for z in rows]
        unknown = [k for k in dict.fromkeys(keys) if k not in self.evaluations]
        found = store.read_evaluations(self.connection, self.context.fingerprint, unknown)
        self.evaluations.update(found)
        self.reused += len(found)
        if found and self.progress:
            self.progress(self.computed, self.reused)
        todo = {k: Candidate(z) for k, z in zip(keys, rows) if k not in self.evaluations}
        run_study(_Batch(self, list(todo.values())), executor=self.executor)
        out = [self.evaluations[k] for k in keys]
        for evaluation in out:
            self.history.append({"n": len(self.history) + 1, "batch": label,
                                 "objective": evaluation.objective, "key": evaluation.key})
        return out

    def objectives(self, vectors, label: str) -> list[float]:
        return [e.objective for e in self.evaluate(vectors, label)]


class _Batch(Study):
    """A batch's candidates not evaluated before, each written to the store as it finishes
    (:func:`hilqual.suite.study.run_study`, on the search's executor)."""

    def __init__(self, evaluator: BatchEvaluator, candidates: list[Candidate]):
        self.evaluator, self.candidates = evaluator, candidates

    def plan(self) -> list[Candidate]:
        return self.candidates

    def work(self):
        return evaluate_candidate, self.evaluator.context

    def rig_key(self, candidate) -> tuple[str, tuple]:
        return ("", ())  # nothing to prepare: the identification prepared its rigs

    def record(self, index: int, candidate, result: Evaluation) -> None:
        evaluator = self.evaluator
        store.write_evaluation(evaluator.connection, evaluator.context.fingerprint, result)
        evaluator.evaluations[result.key] = result
        evaluator.computed += 1
        if evaluator.progress:
            evaluator.progress(evaluator.computed, evaluator.reused)


@dataclass
class SearchResult:
    """How a search ended: the best vector, its objective, why it stopped, what it noted."""

    best_z: list[float]
    best_objective: float
    generations: int
    stop: str
    notes: list[str] = field(default_factory=list)


def cma_popsize(n: int, popsize: int | None) -> int:
    """CMA-ES's population: the spec's, or its default 4 + ⌊3 ln n⌋ (Hansen 2016)."""
    return int(popsize) if popsize else 4 + int(3 * math.log(n))


def de_population(n: int, popsize: int | None) -> int:
    """Differential evolution's population: ``popsize`` (default 5) × the number of parameters."""
    return (int(popsize) if popsize else 5) * n


def _best(evaluator: BatchEvaluator) -> tuple[list[float], float]:
    """The lowest objective asked for so far (the first of equals, in asking order)."""
    best = min(evaluator.history, key=lambda h: h["objective"])
    evaluation = evaluator.evaluations[best["key"]]
    return list(evaluation.z), float(evaluation.objective)


def cma_search(evaluator: BatchEvaluator, x0: Sequence[float], *, sigma0: float,
               budget: int, seed: int, popsize: int | None = None) -> SearchResult:
    """CMA-ES with bounds [0, 1] (Hansen's ``cma``, boundary handling ``BoundTransform``)."""
    import cma

    rng = np.random.default_rng(seed)
    lam = cma_popsize(len(x0), popsize)
    options = {"bounds": [0.0, 1.0], "popsize": lam, "seed": math.nan, "verbose": -9,
               "verb_log": 0, "verb_disp": 0, "maxfevals": budget, "ftarget": 0.0,
               "randn": lambda *shape: rng.standard_normal(shape)}
    notes: list[str] = []
    generations, stop = 0, "budget"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        es = cma.CMAEvolutionStrategy(list(x0), sigma0, options)
        while True:
            ended = es.stop()
            if ended:
                stop = ", ".join(f"{k} ({v})" for k, v in ended.items())
                break
            if generations and len(evaluator.history) + lam > budget:
                break
            candidates = es.ask()
            values = evaluator.objectives(candidates, f"generation {generations}")
            es.tell(candidates, values)
            generations += 1
    notes += sorted({str(w.message).strip() for w in caught})
    best_z, best_objective = _best(evaluator)
    return SearchResult(best_z, best_objective, generations, stop, notes)


def de_search(evaluator: BatchEvaluator, x0: Sequence[float], *, budget: int, seed: int,
              popsize: int | None = None) -> SearchResult:
    """scipy's ``differential_evolution`` in [0, 1]ⁿ, the population evaluated in batches."""
    from scipy.optimize import differential_evolution

    n = len(x0)
    population = de_population(n, popsize)
    generations = [0]

    def batch_map(func, vectors):
        values = evaluator.objectives(list(vectors), f"generation {generations[0]}")
        generations[0] += 1
        return values

    result = differential_evolution(
        _never_called, bounds=[(0.0, 1.0)] * n, maxiter=max(budget // population - 1, 0),
        popsize=population // n, rng=np.random.default_rng(seed), workers=batch_map,
        updating="deferred", polish=False, x0=list(x0), tol=0.0, atol=0.0, init="latinhypercube")
    best_z, best_objective = _best(evaluator)
    return SearchResult(best_z, best_objective, generations[0], str(result.message))


def _never_called(x):  # pragma: no cover - the batch map evaluates instead
    raise RuntimeError("differential evolution evaluates through the batch map")
