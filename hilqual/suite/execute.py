"""The catalogue's tasks as a study: what run-suite, ``pytest --hilqual`` and identify run.

They plan their runs as :class:`~hilqual.suite.runner.Task` lists
(:func:`~hilqual.suite.runner.plan_tasks`) and hand them to :func:`execute`, which runs them
as a :class:`CatalogueStudy` through the one study path (:func:`hilqual.suite.study.run_study`:
each rig prepared once, the tasks on the executor of ``jobs`` / ``scheduler``, longest
first when there are several workers).  A rig whose preparation raises gives each of its
tasks an error result with the exception's type and message, and the other tasks run.
The verdicts are :func:`hilqual.suite.verdicts.evaluate_experiments` on the results.
"""

from __future__ import annotations

import math
import uuid
from pathlib import Path
from typing import Callable, Sequence

from hilqual.suite import runner
from hilqual.suite.linear import LinearResult, LinearTask
from hilqual.suite.runner import TaskResult
from hilqual.suite.study import Study, prepare_rigs, rig_key, rig_label, run_study

__all__ = ["CatalogueStudy", "execute", "prepare_rigs", "rig_key", "rig_label"]


class CatalogueStudy(Study):
    """The suite's tasks (and ``also``: the linear analyses of ``--linear``, run beside them).

    :meth:`evaluate` gives (the results of ``tasks`` in task order, those of ``also`` in
    theirs; an error result where a task's rig could not be prepared or a worker died);
    ``progress(task, result)`` is called as each task finishes.  A subclass adds its own
    question in :meth:`evaluate` (``tests/suite/test_new_study.py``).
    """

    def __init__(self, tasks: Sequence, *, preparing: str | None, also: Sequence = (),
                 progress: Callable | None = None):
        self.tasks, self.also = list(tasks), list(also)
        self.preparing_text, self.progress = preparing, progress
        self.results: list = [None] * (len(self.tasks) + len(self.also))
        self.fingerprint = uuid.uuid4().hex  # a new run: nothing loaded by an earlier one reused
        self._known: dict[str, float] = {}

    def plan(self) -> list:
        return [*self.tasks, *self.also]

    def work(self):
        return runner.run_task_item, self.fingerprint

    def preparing(self, key):
        return self.preparing_text

    def failed(self, task, why: str):
        if isinstance(task, LinearTask):
            return LinearResult(task.experiment_id, {"error": why})
        return TaskResult(task.experiment_id, task.point, task.run_seed, error=why,
                          quiet=task.quiet, quiet_apart=task.quiet_apart)

    def cost(self, task) -> float:
        """The ``duration`` its experiment file states (read once per file)."""
        if task.source not in self._known:
            self._known[task.source] = _duration_s(task.source)
        return self._known[task.source]

    def record(self, index: int, task, result) -> None:
        self.results[index] = result
        if self.progress:
            self.progress(task, result)

    def close(self) -> None:
        from hilqual.executors import forget_run
        from hilqual.fileio import remove_leftovers

        forget_run(self.fingerprint)  # what --jobs 1 loaded in this process
        remove_leftovers(getattr(t, "trace_path", None) for t in self.tasks)  # of killed workers

    def evaluate(self):
        n = len(self.tasks)
        return self.results[:n], self.results[n:]


def _duration_s(source: str) -> float:
    """The ``duration`` an experiment file states [s] (inf when it cannot be read)."""
    try:
        import tomllib

        from hilqual.units import parse_any_quantity

        raw = tomllib.loads(Path(source).read_text(encoding="utf-8"))
        return float(parse_any_quantity(raw.get("duration", "1 s"))[0])
    except Exception:  # noqa: BLE001 - only an ordering hint
        return math.inf


def execute(tasks: Sequence, *, preparing: str | None, jobs: int = 1,
            scheduler: str | None = None, progress=None, stage=None, prepared: set | None = None,
            also: Sequence = ()) -> tuple[list[TaskResult], list[LinearResult]]:
    """Run ``tasks`` (and ``also``) as a :class:`CatalogueStudy`: (the results of ``tasks``,
    those of ``also``, each in task order; an error result where a rig's preparation
    failed)."""
    study = CatalogueStudy(tasks, preparing=preparing, also=also, progress=progress)
    return run_study(study, jobs=max(1, jobs), scheduler=scheduler, stage=stage,
                     prepared=prepared)
