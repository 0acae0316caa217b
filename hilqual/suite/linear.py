"""Each experiment's linear analysis in a run (``run-suite --linear``, ``run --linear``).

A *linear task* is one experiment's linear analysis: the document of
:func:`hilqual.analysis.summary.analysis_document` -- the closed loop linearised from the
twin's compiled step: modes, the motor-hose modes' damping, loop margins -- at
:func:`~hilqual.analysis.summary.default_time`, on the rig, scenario, calibrated tables and
seed of the experiment's first task (its first sweep point at the run's first seed).  The
suite plans one per experiment (:func:`plan_linear_tasks`) and gives them to
:func:`hilqual.suite.execute.execute` with the experiment tasks, so they run on the same
executor (``--jobs 2`` runs them in parallel).  The analysis simulates on its own: the
tasks' seeds, traces, metrics and verdicts are the same with and without it.

A failure is never the run's: an exception is the document ``{"error": failure_text}``
(:func:`hilqual.errors.failure_text`), a rig that is not the twin
``{"error": NOT_TWIN_ERROR}``.  The session writes each document into its experiment's
results.json entry as ``linear_analysis`` (docs/RESULTS.md); the report draws it
(:mod:`hilqual.report.linear`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from hilqual.catalogue.loader import load_experiment
from hilqual.catalogue.scenario import build_scenario
from hilqual.errors import failure_text

__all__ = ["LinearTask", "LinearResult", "NOT_TWIN_ERROR", "plan_linear_tasks",
           "run_linear_task", "with_linear_stages", "add_linear"]

#: the document of an experiment on a rig that is not the twin (``{kind}``: its adapter kind)
NOT_TWIN_ERROR = "the linear analysis needs the twin's compiled step (rig kind {kind})"


@dataclass(frozen=True)
class LinearTask:
    """An experiment's linear analysis: the experiment's first
    :class:`hilqual.suite.runner.Task` (point 0, the run's first seed; its ``seed`` is the
    experiment's own seed plus that run seed), analysed instead of run."""

    of: Any  # hilqual.suite.runner.Task (that module imports this one)

    def __getattr__(self, name: str):
        """The task's values (``experiment_id``, ``rig_path``, ``seed`` ...), read through."""
        if name == "of" or name.startswith("__"):  # unpickling: ``of`` not set yet
            raise AttributeError(name)
        return getattr(self.of, name)


@dataclass
class LinearResult:
    """The analysis document of a linear task, or ``{"error": text}``; ``wall_s`` [s]."""

    experiment_id: str
    document: dict[str, Any]
    wall_s: float = 0.0

    @property
    def error(self) -> str | None:
        return self.document.get("error")


def plan_linear_tasks(tasks) -> list[LinearTask]:
    """One linear task per experiment of the suite's ``tasks``, from its first task."""
    first: dict[str, Any] = {}
    for task in tasks:
        first.setdefault(task.experiment_id, task)
    return [LinearTask(t) for t in first.values()]


def _document(linear: LinearTask) -> dict[str, Any]:
    """The analysis of ``linear`` at the experiment's default time, or the not-the-twin error."""
    from hilqual.adapters import make_adapter
    from hilqual.analysis.summary import analysis_document, default_time
    from hilqual.rig import calibrated_tables

    task = linear.of
    adapter = make_adapter(task.rig_path, overrides=dict(task.rig_overrides) or None)
    if not adapter.linearizable:
        return {"error": NOT_TWIN_ERROR.format(kind=adapter.kind)}
    experiment = load_experiment(task.source, overrides=task.experiment_overrides)
    rig = adapter.parameters
    document = analysis_document(experiment, rig, build_scenario(experiment, rig),
                                 at=default_time(experiment), tables=calibrated_tables(rig),
                                 seed=task.seed)
    if task.point_values:
        document["sweep_point"] = {"index": task.point, "values": dict(task.point_values)}
    return document


def run_linear_task(task: LinearTask) -> LinearResult:
    """Run one linear task; an exception becomes the document ``{"error": text}``."""
    start = time.perf_counter()
    try:
        document = _document(task)
    except Exception as exc:  # noqa: BLE001 - one analysis's failure must not end the suite
        document = {"error": failure_text(exc)}
    return LinearResult(task.experiment_id, document, time.perf_counter() - start)


def with_linear_stages(tick: Callable, stage: Callable[[str], None]) -> Callable:
    """The runner's progress callback: ``tick(task, result)`` for the experiment tasks, a
    ``stage`` line for each linear analysis (which is no experiment run to count)."""

    def _tick(task, result) -> None:
        if not isinstance(result, LinearResult):
            tick(task, result)
            return
        state = f"error: {result.error}" if result.error else "done"
        stage(f"linear analysis of {task.experiment_id}: {state} ({result.wall_s:.1f} s)")

    return _tick


def add_linear(results, documents: Mapping[str, dict] | None) -> None:
    """Each experiment of the typed ``results`` (:class:`hilqual.results.Results`) with a
    linear analysis gets it as ``linear_analysis`` (``documents`` already JSON-safe:
    hilqual.suite.results.clean)."""
    for entry in results.experiments:
        if documents and entry.id in documents:
            entry.linear_analysis = documents[entry.id]
