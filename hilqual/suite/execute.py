"""Prepare, then run: the one execution path of the catalogue's tasks.

run-suite (:mod:`hilqual.suite.session`), ``pytest --hilqual`` and identify's comparison of
the suite all plan their runs as :class:`~hilqual.suite.runner.Task` lists
(:func:`~hilqual.suite.runner.plan_tasks`) and hand them here.  :func:`execute` prepares each
rig the tasks run on once in this process (:meth:`hilqual.adapters.RigAdapter.prepare`: the
twin's tables calibrated into the disk cache and the compiled engine loaded before a pool
forks), then runs the tasks on the executor of ``jobs`` / ``scheduler``
(:func:`~hilqual.suite.runner.run_tasks`).  A rig whose preparation raises gives each of its
tasks an error result with the exception's type and message, and the other tasks run.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Callable, Sequence

from hilqual import timings
from hilqual.suite import runner
from hilqual.suite.runner import TaskResult

__all__ = ["execute", "prepare_rigs", "rig_key", "rig_label"]


def rig_key(task) -> tuple[str, tuple]:
    """The rig a task runs on: (rig path, its ``--set`` overrides sorted), one preparation
    each."""
    return (task.rig_path, tuple(sorted(task.rig_overrides.items())))


def rig_label(key: tuple[str, tuple]) -> str:
    """``gatech-2005.toml`` or ``gatech-2005.toml with amplifier.torque_limit=9 N*m``."""
    path, overrides = key
    changed = ", ".join(f"{k}={v}" for k, v in overrides)
    return Path(path).name + (f" with {changed}" if changed else "")


def _estimate(label: str) -> tuple[str, str]:
    """(the timing to record, what to say before): the first preparation of this source and
    rig here compiles and calibrates; later ones read the cache (:mod:`hilqual.timings`)."""
    from hilqual._jit_cache import source_hash

    first = f"prepare:{source_hash()}:{label}"
    if timings.last_seconds(first) is None:
        return first, "not prepared here before: compiled and calibrated once, then cached"
    return f"{first}:cached", "cached; " + timings.estimate(
        f"{first}:cached", unknown=f"the first time here took {timings.last_seconds(first):.0f} s")


def prepare_rigs(tasks: Sequence, preparing: str | None, *,
                 stage: Callable[[str], None] | None = None,
                 prepared: set | None = None) -> dict[tuple, str]:
    """Prepare each rig of ``tasks`` once; {rig key: error text} of those whose preparation
    raised.

    Parameters
    ----------
    preparing : str or None
        What preparing the rig does, for the stage line (the adapter's ``preparing``); None:
        the rig has nothing to prepare.
    stage : callable, optional
        Called with a line before and after each preparation (with the estimate and the
        time it took).
    prepared : set, optional
        Rig keys prepared before (skipped); the keys prepared here are added to it.
    """
    failed: dict[tuple, str] = {}
    if preparing is None:
        return failed
    done = prepared if prepared is not None else set()
    for key in sorted({rig_key(t) for t in tasks} - done):
        label = rig_label(key)
        timed, hint = _estimate(label)
        if stage:
            stage(f"preparing {label}: {preparing} ({hint})")
        start = time.perf_counter()
        try:
            runner.prepare_rig(key[0], dict(key[1]))
        except Exception as exc:  # noqa: BLE001 - one rig's preparation must not end the run
            failed[key] = f"preparing {label} failed: {type(exc).__name__}: {exc}"
            if stage:
                stage(failed[key])
            continue
        done.add(key)
        timings.record(timed, time.perf_counter() - start)
        if stage:
            stage(f"{label} ready ({time.perf_counter() - start:.1f} s)")
    return failed


def execute(tasks: Sequence, *, preparing: str | None, jobs: int = 1,
            scheduler: str | None = None, progress=None, stage=None, prepared: set | None = None,
            also: Sequence = ()) -> tuple[list[TaskResult], list, dict[tuple, str]]:
    """Prepare the tasks' rigs (:func:`prepare_rigs`), then run them.

    Returns (the results of ``tasks`` in task order, an error result where a rig's
    preparation failed; the results of ``also`` -- more tasks of the same run, such as the
    linear analyses, run beside them -- or None where their rig failed; {rig key: why its
    preparation failed}).

    ``progress(task, result)`` is called as each of ``tasks`` and ``also`` finishes (a failed
    rig's tasks at once).
    """
    also = list(also)
    failed = prepare_rigs([*tasks, *also], preparing, stage=stage, prepared=prepared)
    runnable = [t for t in [*tasks, *also] if rig_key(t) not in failed]
    results = iter(runner.run_tasks(runnable, jobs=max(1, jobs), progress=progress,
                                    scheduler=scheduler) if runnable else [])
    out = []
    for task in tasks:
        error = failed.get(rig_key(task))
        if error is None:
            out.append(next(results))
            continue
        result = TaskResult(task.experiment_id, task.point, task.run_seed, error=error,
                            quiet=task.quiet, quiet_apart=task.quiet_apart)
        if progress:
            progress(task, result)
        out.append(result)
    return out, [None if rig_key(t) in failed else next(results) for t in also], failed
