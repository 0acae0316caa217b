"""Running experiments: spec → Scenario → trace → metrics and health, one task per run.

:func:`run_experiment` is the one run path: an experiment on a rig at a seed gives its trace,
its metrics and its whole-record health (requirement H1).  The suite, sweeps and
identification call it.

A *task* is one experiment at one sweep point and one seed, or -- on a rig that can run quiet
-- the point's one *quiet re-run* (sensor noise, quantisation and gear ripple off: it does not
depend on the seed), on which H1's limit-cycle check is made; the verdicts combine it with each
seed's record (:func:`attach_quiet`).  :func:`run_task` is a plain
function of plain values (paths, dicts, ints) so a process pool can run it; it loads the rig
(the calibrated tables come from the disk cache that :func:`prepare_rig` filled) and the
experiment (once per worker process and run: the seeds and experiments of a run share them),
runs the experiment, writes the trace (first seed only; Parquet or CSV, :func:`write_trace`;
the quiet re-run's beside it as ``<name>.quiet.parquet``) and the frequency responses of its
chirp metrics, and returns what it measured.  Any exception of one task becomes that task's error
with its type and message; the rest of the suite runs.  :func:`run_task_item` is the form
the executors call (:class:`hilqual.suite.execute.CatalogueStudy` runs the tasks, and the
linear tasks of ``--linear``, :mod:`hilqual.suite.linear`, among them).
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hilqual.catalogue.loader import load_experiment, sweep_points
from hilqual.catalogue.schema import Experiment
from hilqual.errors import failure_text
from hilqual.fileio import write_atomic
from hilqual.metrics.health import HealthMetrics, with_quiet
from hilqual.qualify.arrays import TraceArrays
from hilqual.qualify.figures import FigureTable, load_figures
from hilqual.qualify.health import experiment_health
from hilqual.qualify.measure import Measurement, measure
from hilqual.qualify.rigview import RigView
from hilqual.catalogue.scenario import EnvironmentMemo, build_scenario
from hilqual.executors import per_run
from hilqual.suite.linear import LinearResult, LinearTask, run_linear_task
from hilqual.suite.quiet import QuietRun, adapter_of, attach_quiet, quiet_run
from hilqual.suite.traces import trace_identity, write_trace
from hilqual.tracefile import DEFAULT_TRACE_FORMAT, trace_suffix

__all__ = ["Task", "TaskResult", "ExperimentRun", "QuietRun", "run_experiment", "quiet_run",
           "attach_quiet", "prepare_rig", "plan_tasks", "run_task", "run_task_item", "file_sha256",
           "write_trace", "trace_identity"]


@dataclass(frozen=True)
class Task:
    """One experiment at one sweep point and one seed, as plain values a worker can receive.

    ``rig_path`` is a ``--rig`` value (a twin rig file, an FMU, ``traces:DIR``); ``seed`` is
    the noise seed the run uses (the experiment's own ``seed`` plus the run's seed
    ``run_seed``); ``trace_path`` is None when no trace is kept (seeds after the first);
    ``name`` is the run's name (``<id>`` or ``<id>_p<k>``, a recording's file name).
    ``quiet``: this task is the point's quiet re-run; ``quiet_apart``: this seed's record is
    judged with the point's quiet re-run, a task of its own; ``run_id`` the run's id (in the
    trace's metadata).
    """

    experiment_id: str
    source: str
    point: int
    point_values: Mapping[str, Any]
    experiment_overrides: Mapping[str, Any]
    rig_path: str
    rig_overrides: Mapping[str, Any]
    seed: int
    trace_path: str | None
    run_seed: int = 0
    name: str = ""
    quiet: bool = False
    quiet_apart: bool = False
    run_id: str = ""


@dataclass
class TaskResult:
    """What a task measured (or the error that stopped it).

    A quiet re-run's result (``quiet``) holds the health of its limit-cycle check only; a
    seed's result with ``quiet_apart`` holds the record's health, which
    :func:`attach_quiet` completes with it.
    """

    experiment_id: str
    point: int
    run_seed: int = 0
    metrics: dict[str, Measurement] = field(default_factory=dict)
    health: HealthMetrics | None = None
    error: str | None = None
    wall_s: float = 0.0
    trace: str | None = None
    frequency_responses: list[dict] = field(default_factory=list)
    citations: list[str] = field(default_factory=list)
    quiet: bool = False
    quiet_apart: bool = False


@dataclass(frozen=True)
class ExperimentRun:
    """One run of an experiment: its trace, metrics and whole-record health (H1, with the
    quiet re-run's limit-cycle check where the rig can run quiet: ``quiet``)."""

    trace: Any
    metrics: dict[str, Measurement]
    health: HealthMetrics
    quiet: QuietRun | None = None


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes (the rig file as written, before ``--set``)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def prepare_rig(rig_path: str | Path, rig_overrides: Mapping[str, Any]):
    """The rig of ``rig_path`` (a ``--rig`` value) with ``rig_overrides``, prepared
    (:meth:`hilqual.adapters.RigAdapter.prepare`: a twin's tables calibrated into the disk
    cache, the compiled engine loaded) in this process before a pool forks, so the workers
    only read the cache and no two processes calibrate the same rig at once."""
    from hilqual.adapters import make_adapter

    adapter = make_adapter(str(rig_path), overrides=dict(rig_overrides) or None)
    adapter.prepare()
    return adapter


def run_experiment(experiment: Experiment, rig, *, seed: int, tables=None,
                   view: RigView | None = None, name: str | None = None,
                   environment=None, quiet: QuietRun | str | None = "run") -> ExperimentRun:
    """Run ``experiment`` on a rig at noise ``seed``: its trace, metrics and health (H1).

    Parameters
    ----------
    experiment : Experiment
    rig : RigParameters or a rig adapter (:mod:`hilqual.adapters`: the twin, an FMU,
        recorded runs); a RigParameters runs on the twin with ``tables``
    seed : int  the noise seed (bit-identical results for the same seed)
    tables : Tables, optional  the twin's controller tables (default: calibrated on ``rig``)
    view : RigView, optional  what the qualification knows of the rig (default: the adapter's)
    name : str, optional  the run's name for a recorded rig (``<id>_p<k>`` at a sweep point)
    environment : Environment, optional  the experiment's environment already built on the
        rig (:func:`hilqual.catalogue.scenario.environment_on_rig`; default: built here)
    quiet : "run", a QuietRun, or "apart"
        Where a rig can run quiet, H1's limit-cycle check reads the quiet re-run: ``"run"``
        makes it here (:func:`quiet_run`), a :class:`QuietRun` is one made before (it does
        not depend on the seed: several seeds share one), ``"apart"`` leaves it to the
        caller (the health is the record's part; :func:`attach_quiet` completes it).  On a
        rig that cannot run quiet every value reads the record alone.

    Raises
    ------
    SimulationError, InputError (a TraceError for a recording that cannot be used)

    Examples
    --------
    S3's speed step on the thesis rig, at noise seed 0, with its quiet re-run for H1:

    >>> from hilqual.catalogue.loader import load_experiment
    >>> from hilqual.paths import DEFAULT_CATALOGUE
    >>> from hilqual.rig import load_rig
    >>> run = run_experiment(load_experiment(DEFAULT_CATALOGUE / "S3-speed-step.toml"),
    ...                      load_rig(), seed=0)
    >>> round(run.metrics["delay_s"].value, 6), run.health.passed, run.quiet is not None
    (0.009, True, True)
    """
    from hilqual.adapters import rig_view

    adapter = adapter_of(rig, tables)
    view = rig_view(adapter) if view is None else view
    scenario = build_scenario(experiment, adapter.parameters, environment=environment)
    trace = adapter.run(name or experiment.id, scenario, seed)
    # the scenario's environment was built on the rig the view describes: measured, not rebuilt
    built = scenario.environment if view.rig is adapter.parameters else None
    arrays = TraceArrays(trace)  # the columns as arrays, read once for metrics and health
    metrics = measure(experiment, trace, view, environment=built, arrays=arrays)
    runs_quiet = bool(getattr(adapter, "runs_quiet", False))
    health = experiment_health(experiment, trace, view, quiet=runs_quiet, arrays=arrays)
    if runs_quiet and quiet == "run":
        quiet = quiet_run(experiment, adapter, name=name, environment=scenario.environment)
    if isinstance(quiet, QuietRun):
        health = with_quiet(health, quiet.health)
    return ExperimentRun(trace, metrics, health, quiet if isinstance(quiet, QuietRun) else None)


def plan_tasks(experiments, *, rig_path: str | None, rig_overrides: Mapping[str, Any],
               experiment_overrides: Mapping[str, Any], seeds=(0,), traces_dir: Path | None,
               figures: FigureTable, quiet: bool = False,
               trace_format: str = DEFAULT_TRACE_FORMAT, run_id: str = "") -> list[Task]:
    """One task per experiment, sweep point and seed, in catalogue order.

    The trace is kept for the first seed only (the report plots it; the others are measured),
    as ``traces_dir/<name>.parquet`` or ``.csv`` (``trace_format``).
    ``quiet`` (the rig can run quiet): one more task per sweep point, its quiet re-run (H1's
    limit-cycle check), shared by the point's seeds; without it each seed's task makes its
    own.  Raises CatalogueError (through :func:`load_experiment`) when an override or sweep
    point makes an experiment invalid, before anything runs.
    """
    tasks, traces_dir = [], traces_dir and Path(traces_dir).resolve()  # written via no link
    for experiment in experiments:
        points = sweep_points(experiment)
        for k, point in enumerate(points):
            overrides = {**experiment_overrides, **point}
            # validate the point now: a bad override is an input error, nothing runs
            spec = load_experiment(experiment.source, figures=figures, overrides=overrides)
            point_rig = {key[4:]: v for key, v in point.items() if key.startswith("rig.")}
            name = experiment.id if len(points) == 1 else f"{experiment.id}_p{k}"
            common = dict(experiment_id=experiment.id, source=str(experiment.source), point=k,
                          point_values=dict(point), experiment_overrides=overrides,
                          rig_path=str(rig_path or spec.rig_path),
                          rig_overrides={**rig_overrides, **point_rig}, name=name,
                          run_id=run_id)
            stem, suffix = None if traces_dir is None else str(traces_dir / name), \
                trace_suffix(trace_format)
            for n, run_seed in enumerate(seeds):
                trace = None if stem is None or n > 0 else f"{stem}{suffix}"
                tasks.append(Task(**common, seed=int(spec.seed) + int(run_seed), trace_path=trace,
                                  run_seed=int(run_seed), quiet_apart=quiet))
            if quiet:
                trace = None if stem is None else f"{stem}.quiet{suffix}"
                tasks.append(Task(**common, seed=int(spec.seed) + int(seeds[0]), trace_path=trace,
                                  run_seed=int(seeds[0]), quiet=True))
    return tasks


def _frequency_response_file(trace_path: str, spec, measurement: Measurement) -> dict | None:
    """Write a chirp metric's frequency response beside the trace (for the report)."""
    result = measurement.detail
    response = getattr(result, "response", None)
    if response is None:
        return None
    path = Path(trace_path).with_suffix(f".{spec.name}.frf.json")
    document = {
        "metric": spec.name, "input": spec.input, "output": spec.output,
        "frequency_hz": response.frequency_hz.tolist(),
        "magnitude_db": (20.0 * np.log10(np.abs(response.response))).tolist(),
        "phase_deg": np.degrees(np.unwrap(np.angle(response.response))).tolist(),
        "coherence": response.coherence.tolist(), "coherent": response.valid.tolist(),
        "bandwidth_90deg_hz": _finite(getattr(result, "bandwidth_90deg_hz", None)),
        "bandwidth_3db_hz": _finite(getattr(result, "bandwidth_3db_hz", None)),
    }
    write_atomic(path, json.dumps(document), no_links=True)
    return {"metric": spec.name, "input": spec.input, "output": spec.output, "file": str(path)}


def _finite(value) -> float | None:
    return float(value) if value is not None and math.isfinite(value) else None


class _Loaded:
    """What the tasks of one run load alike, loaded once per process instead of once per task.

    The reference figures, each experiment (by file and overrides), each stateless adapter
    (by ``--rig`` value and overrides: the twin's frozen rig, its tables read from the disk
    cache at each run) and each experiment's environment on its rig (by
    :func:`~hilqual.catalogue.scenario.environment_key`).  Every one is immutable, so a task
    given a loaded one runs exactly as on a fresh load.  A rig that holds state (an FMU
    instance, a folder listing: not ``stateless``) is made afresh for each task.
    """

    def __init__(self) -> None:
        self._figures = None
        self._experiments: dict[tuple, Experiment] = {}
        self._adapters: dict[tuple, Any] = {}
        self.environment = EnvironmentMemo()

    def experiment(self, source: str, overrides: Mapping[str, Any]) -> Experiment:
        key = (source, _frozen(overrides))
        if key not in self._experiments:
            if self._figures is None:
                self._figures = load_figures()
            self._experiments[key] = load_experiment(source, figures=self._figures,
                                                     overrides=overrides)
        return self._experiments[key]

    def adapter(self, rig_path: str, overrides: Mapping[str, Any]):
        from hilqual.adapters import make_adapter

        key = (rig_path, _frozen(overrides))
        if key in self._adapters:
            return self._adapters[key]
        adapter = make_adapter(rig_path, overrides=dict(overrides) or None)
        if adapter.stateless:  # an FMU instance or a folder listing is made afresh per task
            self._adapters[key] = adapter
        return adapter


def _frozen(mapping: Mapping[str, Any]) -> str:
    """A mapping of plain values (overrides) as a key."""
    return json.dumps(mapping, sort_keys=True, default=repr)


def run_task(task: Task, loaded: _Loaded | None = None) -> TaskResult:
    """Run one task: simulate, write the trace, measure.  Never raises for a run problem.

    ``loaded``: what the tasks of the same run share (default: load everything afresh).
    """
    start = time.perf_counter()
    result = TaskResult(task.experiment_id, task.point, task.run_seed, quiet=task.quiet)
    loaded = _Loaded() if loaded is None else loaded
    try:
        from hilqual import citations

        experiment = loaded.experiment(task.source, task.experiment_overrides)
        adapter = loaded.adapter(task.rig_path, task.rig_overrides)
        result.quiet_apart = task.quiet_apart and bool(getattr(adapter, "runs_quiet", False))
        with citations.collecting() as used:  # the models and metrics that ran say who they follow
            environment = loaded.environment(experiment, adapter.parameters)
            if task.quiet:
                _run_quiet(task, experiment, adapter, environment, result)
            else:
                _run_record(task, experiment, adapter, environment, result)
        result.citations = list(used)
    except Exception as exc:  # noqa: BLE001 - one experiment's failure must not end the suite
        result.error = failure_text(exc)
    result.wall_s = time.perf_counter() - start
    return result


def _run_record(task: Task, experiment, adapter, environment, result: TaskResult) -> None:
    """A seed's run: metrics and health, the trace and frequency responses when kept."""
    run = run_experiment(experiment, adapter, seed=task.seed, name=task.name or None,
                         environment=environment,
                         quiet="apart" if result.quiet_apart else "run")
    result.metrics, result.health = run.metrics, run.health
    if task.trace_path is not None:
        write_trace(run.trace, task.trace_path, trace_identity(task), no_links=True)
        result.trace = task.trace_path
        for spec in experiment.metrics:
            written = _frequency_response_file(task.trace_path, spec, run.metrics[spec.name])
            if written:
                result.frequency_responses.append(written)


def _run_quiet(task: Task, experiment, adapter, environment, result: TaskResult) -> None:
    """A point's quiet re-run: H1's limit-cycle check, and its trace when kept."""
    run = quiet_run(experiment, adapter, name=task.name or None, environment=environment,
                    seed=task.seed)
    if run is None:
        result.error = f"the rig ({adapter.kind}) cannot run quiet"
        return
    result.health = run.health
    if task.trace_path is not None and run.trace is not None:
        write_trace(run.trace, task.trace_path, trace_identity(task), no_links=True)
        result.trace = task.trace_path


def run_task_item(context: str, task: Task | LinearTask) -> TaskResult | LinearResult:
    """The study's worker (:class:`hilqual.suite.execute.CatalogueStudy`): the context is the
    run's fingerprint, which keys the worker's :class:`_Loaded` (one run at a time per
    process); a linear task gives its analysis."""
    if isinstance(task, LinearTask):
        return run_linear_task(task)
    return run_task(task, per_run(context, _Loaded))
