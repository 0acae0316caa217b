"""One way to run a study: plan → prepare → execute → record → evaluate.

Every study -- run-suite, ``pytest --hilqual`` and identify's comparison
(:class:`hilqual.suite.execute.CatalogueStudy`), a sweep
(:class:`hilqual.sweep.runner.SweepStudy`), the envelope map
(:class:`hilqual.envelope.run.EnvelopeStudy`) -- is a :class:`Study` handed to
:func:`run_study`, which:

1. asks the study for its tasks (:meth:`Study.plan`);
2. prepares each rig they run on once in this process (:func:`prepare_rigs`: the twin's
   tables calibrated into the disk cache, the compiled engine loaded before a pool forks);
   a rig whose preparation raises gives each of its tasks the study's error result
   (:meth:`Study.failed`) and the other tasks run;
3. runs the tasks on the executor of ``jobs`` / ``scheduler`` (:mod:`hilqual.executors`),
   each as ``worker(context, task)`` (:meth:`Study.work`), and hands each result to
   :meth:`Study.record` as it finishes (a sweep writes its SQLite row then: an interrupted
   sweep keeps what finished).  A worker process that dies gives every task without a
   result the study's error result; an interruption ends the workers and propagates;
4. calls :meth:`Study.close` (also on an interruption), then returns :meth:`Study.evaluate`.

A task names the rig it runs on by :meth:`Study.rig_key` (default :func:`rig_key`: the
task's ``rig_path`` and ``rig_overrides``).  Results reach the study with the task's index
in the plan, so a study that keeps them in plan order gives the same answer for any
``--jobs``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from hilqual import timings

__all__ = ["Study", "run_study", "prepare_rigs", "rig_key", "rig_label"]


class Study:
    """What :func:`run_study` asks of a study; a study subclasses it and fills it in."""

    def plan(self) -> Sequence:
        """The tasks, in the order their results are indexed."""
        raise NotImplementedError

    def work(self) -> tuple[Callable[[Any, Any], Any], Any]:
        """(``worker``, ``context``): each task runs as ``worker(context, task)`` -- a
        module-level function and plain values, so a process pool or Dask can run it."""
        raise NotImplementedError

    def rig_key(self, task) -> tuple[str, tuple]:
        """The rig ``task`` runs on (one preparation each)."""
        return rig_key(task)

    def preparing(self, key: tuple[str, tuple]) -> str | None:
        """What preparing the rig ``key`` does, for the stage line (an adapter's
        ``preparing``); None: nothing to prepare."""
        return None

    def failed(self, task, why: str):
        """The result of a task that did not run: its rig's preparation failed, or a worker
        process died (``why`` says which)."""
        raise RuntimeError(why)

    def cost(self, task) -> float:
        """How long ``task`` takes, roughly: with several workers the longest go first."""
        return 0.0

    def record(self, index: int, task, result) -> None:
        """Called with each result as it arrives (completion order), and its task's index."""

    def close(self) -> None:
        """Called once the tasks have ended or stopped (also on an interruption)."""

    def evaluate(self) -> Any:
        """The study's answer, once every result is recorded (what :func:`run_study`
        returns)."""
        return None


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


def prepare_rigs(rigs: Mapping[tuple, str | None], *,
                 stage: Callable[[str], None] | None = None,
                 prepared: set | None = None) -> dict[tuple, str]:
    """Prepare each rig once; {rig key: error text} of those whose preparation raised.

    Parameters
    ----------
    rigs : {rig key: what preparing it does}
        The stage line's text (the adapter's ``preparing``); None: nothing to prepare.
    stage : callable, optional
        Called with a line before and after each preparation (with the estimate and the
        time it took).
    prepared : set, optional
        Rig keys prepared before (skipped); the keys prepared here are added to it.
    """
    from hilqual.suite import runner

    failed: dict[tuple, str] = {}
    done = prepared if prepared is not None else set()
    for key in sorted(k for k, text in rigs.items() if text is not None and k not in done):
        label = rig_label(key)
        timed, hint = _estimate(label)
        if stage:
            stage(f"preparing {label}: {rigs[key]} ({hint})")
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


def _work(shared: tuple, item: tuple) -> tuple[int, Any]:
    """The executors' calling form: (index, the study's worker on the task)."""
    worker, context = shared
    index, task = item
    return index, worker(context, task)


def run_study(study: Study, *, jobs: int = 1, scheduler: str | None = None, executor=None,
              stage: Callable[[str], None] | None = None, prepared: set | None = None) -> Any:
    """Plan, prepare, run, record and evaluate ``study`` (the module docstring).

    ``executor``: one made by the caller (a sweep connects before it writes anything; the
    caller closes it), else one of ``jobs`` / ``scheduler`` made and closed here.
    ``prepared``: rig keys prepared before (:func:`prepare_rigs`).
    """
    try:
        tasks = list(study.plan())
        rigs = {study.rig_key(t) for t in tasks}
        failed = prepare_rigs({key: study.preparing(key) for key in rigs}, stage=stage,
                              prepared=prepared)
        runnable = []
        for index, task in enumerate(tasks):
            why = failed.get(study.rig_key(task))
            if why is None:
                runnable.append((index, task))
            else:
                study.record(index, task, study.failed(task, why))
        if runnable:
            _execute(study, runnable, jobs, scheduler, executor)
    finally:
        study.close()
    return study.evaluate()


def _execute(study: Study, runnable: list, jobs: int, scheduler: str | None, given) -> None:
    """Run ``runnable`` ((index, task) pairs) on the executor, recording each result."""
    from concurrent.futures.process import BrokenProcessPool

    from hilqual.executors import make_executor

    executor = given if given is not None else make_executor(
        1 if len(runnable) <= 1 else jobs, scheduler)
    if executor.workers > 1:
        runnable = sorted(runnable, key=lambda item: -study.cost(item[1]))
    left = dict(runnable)
    try:
        for index, result in executor.imap_unordered(_work, study.work(), runnable):
            study.record(index, left.pop(index), result)
    except BrokenProcessPool as exc:
        getattr(executor, "abort", executor.close)()
        why = f"not run to its end: a worker process died ({type(exc).__name__}: {exc})"
        for index, task in sorted(left.items()):
            study.record(index, task, study.failed(task, why))
        return
    except BaseException:
        getattr(executor, "abort", executor.close)()
        raise
    if given is None:
        executor.close()
