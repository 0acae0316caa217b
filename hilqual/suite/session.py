"""One run of the suite, end to end: validate → run → evaluate → record → write.

:func:`run_session` is what ``hilqual run`` and ``hilqual run-suite`` call.  Every input is
validated before anything runs or is written (a bad catalogue, figure file, rig, ``--set``,
seed, output folder, history or baseline raises an :class:`~hilqual.errors.InputError`:
exit 2, nothing run, nothing written; :mod:`hilqual.suite.checks`).

Each experiment runs at every seed of the run (``seeds``, default 0, 1, 2): its own ``seed``
plus each.  A criterion passes only when it passes at every seed.  The twin's rigs are
calibrated once in this process before the tasks run; a rig whose calibration raises makes
each of its experiments an error verdict with the exception's type and message, and the
rest of the suite runs.  With ``linear`` each experiment's linear analysis runs as one more
task and goes into its entry (:mod:`hilqual.suite.linear`).

**The order of the final writes** (all inside :func:`hilqual.interrupts.deferred_signals`:
SIGINT/SIGTERM arriving then are held and raised after the last one, so an interruption
stops the run before the record or after all of it, never half-way):

1. the history row (``--history``; one transaction, waited for when another process holds
   the file locked, ``--history-wait``).  A run that could not be recorded (locked too long,
   disk full, I/O error) fails the gate: exit 1, ``gate.history.error`` in results.json says
   why and junit.xml has a failing case ``history``;
2. ``junit.xml``;
3. ``results.json`` last: a run folder with results.json is complete (the report,
   ``approve`` and ``--baseline`` read it).

The traces and frequency-response files were written by the tasks before, each through
:func:`hilqual.fileio.write_atomic` (a unique temporary file, fsynced, renamed).  A results
file that cannot be written (disk full) is an :class:`RunNotWritten` (exit 1) saying whether
the history holds the run.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import os
import secrets
import sqlite3
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from hilqual import __version__
from hilqual.catalogue.loader import load_catalogue
from hilqual.errors import HilqualError, InputError, did_you_mean
from hilqual.interrupts import deferred_signals, terminate_as_interrupt
from hilqual.qualify.figures import FIGURES_FILE, load_figures
from hilqual.results import History, Results, schema2, write_junit, write_results
from hilqual.suite import results as results_io
from hilqual import store
from hilqual.adapters import make_adapter
from hilqual.baselines.document import gate_traces
from hilqual.rig.params import split_overrides
from hilqual.suite import checks, describe, linear as linear_tasks
from hilqual.suite.checks import DEFAULT_SEEDS, parse_seeds
from hilqual.suite.describe import fitted_by_experiment
from hilqual.suite.execute import execute
from hilqual.suite.runner import plan_tasks
from hilqual.suite.verdicts import Outcome, evaluate_experiments, find_regressions, gate_failures
from hilqual.paths import APPROVED_DIR, DEFAULT_CATALOGUE

__all__ = ["SessionOptions", "SessionResult", "RunNotWritten", "run_session",
           "DEFAULT_CATALOGUE", "DEFAULT_SEEDS", "parse_set_pairs", "parse_seeds",
           "catalogue_sha256", "fitted_by_experiment", "run_seeds"]

EXIT_OK, EXIT_FAIL = 0, 1


@dataclass
class SessionOptions:
    catalogue: Path = DEFAULT_CATALOGUE
    ids: Sequence[str] = ()
    pattern: str | None = None
    out: Path | None = None
    jobs: int = 1
    scheduler: str | None = None     # a Dask scheduler address (hilqual.executors)
    seeds: tuple[int, ...] = DEFAULT_SEEDS
    rig: str | None = None
    sets: dict[str, Any] = field(default_factory=dict)
    baseline: str | None = None      # None: history; "none": no check; else a results.json
    history: Path | None = Path("reports") / "history.sqlite"
    figures: Path | None = None
    strict: bool = False
    record: bool = True
    history_wait: float = store.DEFAULT_WAIT_S   # seconds a locked history is waited for
    linear: bool = False             # each experiment's linear analysis (--linear)
    trace_format: str = "parquet"    # the run's trace files: parquet | csv (--trace-format)
    trace_baseline: Path | None = APPROVED_DIR   # approved traces' folder (None: not compared)


class RunNotWritten(HilqualError):
    """results.json or junit.xml could not be written (a full disk, an I/O error): exit 1."""


@dataclass
class SessionResult:
    exit_code: int
    run_dir: Path
    results: Results
    outcomes: list[Outcome]
    regressions: list[dict]
    failures: list
    baseline: dict | None = None
    #: the run folder resolved when the run was planned: the final writes reach it through
    #: no symbolic link (one swapped in meanwhile is refused: RunNotWritten)
    resolved_dir: Path | None = None

    @property
    def document(self) -> dict:
        """The results in the shape of schema 2 (:func:`hilqual.results.schema2`), for the
        readers that walk that dict (the summary printed after a run)."""
        return schema2(self.results)


def parse_set_pairs(pairs: Sequence[str]) -> dict[str, str]:
    """``["motor.rotor_inertia=0.02 kg*m^2", ...]`` → dict; a pair without '=' is an error."""
    out = {}
    for pair in pairs or ():
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--set needs KEY=VALUE, got {pair!r}", key="--set")
        value = value.strip().strip('"').strip("'")
        try:
            out[key.strip()] = float(value) if value.replace(".", "", 1).isdigit() else value
        except ValueError:  # pragma: no cover
            out[key.strip()] = value
    return out


def catalogue_sha256(experiments, figures_file: Path) -> str:
    """Hash of what the verdicts depend on besides the rig: the experiment files and figures."""
    digest = hashlib.sha256()
    for path in sorted({Path(e.source) for e in experiments}, key=lambda p: p.name):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    digest.update(Path(figures_file).read_bytes())
    return digest.hexdigest()


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _run_id() -> str:
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return f"{stamp}-{secrets.token_hex(3)}"


def _select(catalogue, options: SessionOptions):
    if options.ids:
        missing = [i for i in options.ids if i not in catalogue.ids()]
        if missing:
            hints = [f"{m!r} ({h})" if (h := did_you_mean(m, catalogue.ids())) else repr(m)
                     for m in missing]
            raise InputError(f"unknown experiment id(s) {', '.join(hints)}; known: "
                             f"{', '.join(catalogue.ids())}", file=str(catalogue.directory),
                             key="ID")
        return tuple(catalogue.get(i) for i in options.ids)
    chosen = catalogue.select(options.pattern)
    if not chosen:
        hint = did_you_mean(options.pattern, catalogue.ids(), n=3, cutoff=0.4)
        hint = f" ({hint})" if hint else ""
        raise InputError(f"-k {options.pattern!r} selects no experiment{hint}; ids: "
                         f"{', '.join(catalogue.ids())}", file=str(catalogue.directory),
                         key="-k")
    return chosen


def _baseline(options: SessionOptions, rig_file_sha: str, catalogue_sha: str, seeds):
    if options.baseline == "none":
        return None, {}
    if options.baseline:
        return checks.read_baseline(options.baseline)
    if options.history is None:
        return None, {}
    return store.baseline_from_history(options.history, rig_file_sha256=rig_file_sha,
                                       catalogue_sha256=catalogue_sha, seeds=seeds,
                                       timeout_s=options.history_wait)


def run_seeds(adapter, seeds: Sequence[int]) -> tuple[int, ...]:
    """The seeds a run uses on ``adapter``: all of them, but one for recorded runs (a
    recording is what it is; its noise cannot be drawn again)."""
    return tuple(seeds) if adapter.draws_noise else tuple(seeds)[:1]


def _run_dir(options: SessionOptions, run_id: str) -> Path:
    return Path(options.out) if options.out else Path("reports") / run_id


@dataclass
class _Plan:
    """Everything a run needs, validated before anything runs."""

    options: SessionOptions
    figures: Any
    figures_file: Path
    experiments: tuple
    catalogue: dict
    adapter: Any
    rig_overrides: dict
    seeds: tuple[int, ...]
    run_id: str
    run_dir: Path
    tasks: list
    rig_file_sha: str
    baseline: dict | None
    baseline_values: dict
    resolved_dir: Path    # run_dir with every link resolved when planned (SessionResult)


def _check_overrides(options: SessionOptions, experiments, rig_spec: str):
    """(rig overrides, experiment overrides) of ``--set``, every key checked (module doc)."""
    rig_overrides, exp_overrides = split_overrides(options.sets)
    rig_file = rig_spec if options.rig else experiments[0].rig_path
    if rig_overrides and not str(rig_spec).startswith("traces:"):
        checks.check_rig_keys(rig_overrides, rig_file)
    checks.check_experiment_keys(exp_overrides, rig_file, experiments[0].source)
    return rig_overrides, exp_overrides


def _check_outputs(options: SessionOptions, run_dir: Path) -> None:
    """The run folder and the history can be written (nothing is written here)."""
    checks.check_out_folder(run_dir)
    if options.record and options.history is not None:
        checks.check_history(Path(options.history), options.history_wait)


def _plan(options: SessionOptions) -> _Plan:
    """Load and check the figures, the catalogue, the rig, the overrides, the baseline and the
    outputs, in that order; nothing is written."""
    figures_file = Path(options.figures) if options.figures else FIGURES_FILE
    figures = load_figures(figures_file)
    catalogue = load_catalogue(options.catalogue, figures=figures)
    experiments = _select(catalogue, options)
    rig_spec = options.rig or str(experiments[0].rig_path)
    base = make_adapter(rig_spec)
    rig_overrides, exp_overrides = _check_overrides(options, experiments, rig_spec)
    adapter = make_adapter(rig_spec, overrides=rig_overrides) if rig_overrides else base
    seeds = run_seeds(adapter, options.seeds)
    run_id = _run_id()
    run_dir = _run_dir(options, run_id)
    tasks = plan_tasks(experiments, rig_path=options.rig, rig_overrides=rig_overrides,
                       experiment_overrides=exp_overrides, seeds=seeds,
                       traces_dir=run_dir.resolve() / "traces", figures=figures,
                       quiet=adapter.runs_quiet, trace_format=options.trace_format,
                       run_id=run_id)
    checks.check_rigs(adapter, tasks)
    rig_file_sha = describe.rig_file_sha256(adapter)
    catalogue_sha = catalogue_sha256(catalogue.experiments, figures_file)
    baseline, baseline_values = _baseline(options, rig_file_sha, catalogue_sha, seeds)
    _check_outputs(options, run_dir)
    info = {"directory": str(catalogue.directory), "sha256": catalogue_sha,
            "figures": str(figures_file), "partial": len(experiments) != len(catalogue),
            "selection": options.pattern or (" ".join(options.ids) if options.ids else None),
            "experiments": [e.id for e in experiments], "overrides": exp_overrides}
    return _Plan(options, figures, figures_file, experiments, info, adapter, rig_overrides,
                 seeds, run_id, run_dir, tasks, rig_file_sha, baseline, baseline_values,
                 run_dir.resolve())


def _stage(progress, text: str) -> None:
    stage = getattr(progress, "stage", None)
    if stage is not None:
        stage(text)


def _execute(plan: _Plan, progress) -> tuple[list, dict[str, dict]]:
    """Prepare each rig once, then run every task and linear task on the executor
    (:func:`hilqual.suite.execute.execute`): task results in task order (an error result
    where the rig's preparation failed) and {experiment id: linear analysis (its error where
    the rig's preparation failed)}."""
    linear = linear_tasks.plan_linear_tasks(plan.tasks) if plan.options.linear else []
    done = [0]

    def _tick(task, result):
        done[0] += 1
        if progress:
            progress(task, result, done[0], len(plan.tasks))

    def stage(text):
        _stage(progress, text)

    results, linear_results = execute(
        plan.tasks, preparing=plan.adapter.preparing, jobs=plan.options.jobs,
        scheduler=plan.options.scheduler, progress=linear_tasks.with_linear_stages(_tick, stage),
        stage=stage, also=linear)
    return results, results_io.clean({t.experiment_id: r.document
                                      for t, r in zip(linear, linear_results)})


def _document(plan: _Plan, task_results, linear: dict[str, dict], started_at: str):
    """Evaluate the runs: outcomes, regressions, the gate's count and the typed results (with
    the reference features, each experiment's ``linear`` analysis and its traces against the
    approved ones: one that left its tube fails the gate)."""
    options = plan.options
    outcomes = evaluate_experiments(plan.experiments, task_results, plan.figures, seeds=plan.seeds,
                                    fitted=fitted_by_experiment(plan.experiments, plan.adapter),
                                    strict=options.strict)
    regressions = find_regressions(outcomes, plan.baseline_values, plan.figures)
    counted = gate_failures(outcomes)
    exit_code = EXIT_FAIL if counted or regressions else EXIT_OK
    results = results_io.build_results(
        outcomes, run_id=plan.run_id, started_at=started_at, finished_at=_now(),
        seeds=plan.seeds, rig=describe.rig_info(plan.adapter, plan.rig_file_sha,
                                                plan.rig_overrides),
        catalogue=plan.catalogue, version=__version__, run_dir=plan.run_dir,
        regressions=regressions, baseline=plan.baseline, strict=options.strict,
        exit_code=exit_code, citations=describe.registered_citations(task_results),
        complete=(lambda draft: describe.add_references(draft, plan.run_dir),
                  lambda draft: gate_traces(draft, plan.run_dir, plan.experiments,
                                            options.trace_baseline)))
    linear_tasks.add_linear(results, linear)
    return SessionResult(results.gate.exit_code, plan.run_dir, results, outcomes, regressions,
                         counted, plan.baseline, plan.resolved_dir)


def _record(result: SessionResult, options: SessionOptions) -> None:
    """Step 1 of the final writes: the history row.  A run that cannot be recorded fails the
    gate (exit 1); ``gate.history`` says where it was (or was not) recorded and why."""
    gate = result.results.gate
    gate.history = History(file=None if options.history is None else str(options.history))
    if not options.record or options.history is None:
        return
    try:
        store.record_run(options.history, result.results, finished_at=_now(),
                         exit_code=result.exit_code, timeout_s=options.history_wait)
    except (InputError, sqlite3.Error, OSError) as exc:
        gate.history.error = f"the run was not recorded: {type(exc).__name__}: {exc}"
        gate.fail()
        result.exit_code = EXIT_FAIL
        print(f"hilqual: error: {gate.history.error} ({options.history})", file=sys.stderr,
              flush=True)
        return
    gate.history.recorded = True


def _write(result: SessionResult) -> None:
    """Steps 2 and 3: junit.xml, then results.json (its presence = a complete run folder)."""
    try:
        into, no_links = result.resolved_dir or result.run_dir, result.resolved_dir is not None
        write_junit(result.results, into, no_links=no_links)
        write_results(result.results, into, no_links=no_links)
    except OSError as exc:
        history = result.results.gate.history
        where = (f"the history {history.file} holds the run {result.results.run_id}"
                 if history is not None and history.recorded
                 else "the run is not in the history either")
        raise RunNotWritten(f"cannot write junit.xml and results.json into {result.run_dir}: "
                            f"{exc.strerror or exc}; {where}") from None


def run_session(options: SessionOptions,
                progress: Callable[[Any, Any, int, int], None] | None = None) -> SessionResult:
    """Validate, run, evaluate, record and write one run; returns the exit code and document.

    Raises
    ------
    InputError  before anything runs or is written (exit 2)
    RunNotWritten  results.json or junit.xml could not be written (exit 1)
    KeyboardInterrupt  SIGINT/SIGTERM; during the final writes only after the last of them

    Examples
    --------
    One experiment at one seed, into the folder ``run`` (no history, no report):

    >>> result = run_session(SessionOptions(ids=("S3-speed-step",), seeds=(0,), out="run",
    ...                                     history=None))
    >>> result.exit_code, sorted(p.name for p in result.run_dir.iterdir())[:2]
    (0, ['junit.xml', 'results.json'])
    """
    with terminate_as_interrupt():
        plan = _plan(options)
        started_at = _now()
        result = _document(plan, *_execute(plan, progress), started_at)
        with deferred_signals(notify=_interrupt_noted, reraise=False) as noted:
            _record(result, options)
            _write(result)
        if noted:
            print(f"hilqual: stopped by signal {noted[0]} after the run was recorded and its "
                  f"results written ({result.run_dir})", file=sys.stderr, flush=True)
            raise KeyboardInterrupt
    return result


def _interrupt_noted(signum: int) -> None:
    print(f"hilqual: signal {signum} received while the run is being recorded: stopping once "
          "the history, junit.xml and results.json are written", file=sys.stderr, flush=True)


def environment_is_ci() -> bool:
    """Plain output: not a terminal, or a CI environment variable set."""
    return not sys.stderr.isatty() or bool(os.environ.get("CI"))
