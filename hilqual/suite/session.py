"""One run of the suite, end to end: validate → run → evaluate → write → record.

:func:`run_session` is what ``hilqual run`` and ``hilqual run-suite`` call.  Every input is
validated before anything runs (a bad catalogue, figure file, rig, ``--set`` or seed raises an
:class:`~hilqual.errors.InputError`: exit 2, nothing run).  The final writes (results.json,
junit.xml, the history row) happen with SIGINT/SIGTERM blocked, so an interruption either
stops the run before any of them or after all of them.

Each experiment runs at every seed of the run (``seeds``, default 0, 1, 2): its own ``seed``
plus each.  A criterion passes only when it passes at every seed.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import os
import secrets
import signal
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from hilqual import __version__
from hilqual.catalogue.loader import load_catalogue
from hilqual.errors import InputError
from hilqual.qualify.figures import FIGURES_FILE, load_figures
from hilqual.suite import results as results_io
from hilqual import store
from hilqual.adapters import make_adapter
from hilqual.rig.params import split_overrides
from hilqual.suite.runner import file_sha256, plan_tasks, prepare_rig, run_tasks
from hilqual.suite.verdicts import Outcome, evaluate_experiments, find_regressions, gate_failures
from hilqual.paths import DEFAULT_CATALOGUE

__all__ = ["SessionOptions", "SessionResult", "run_session", "DEFAULT_CATALOGUE",
           "DEFAULT_SEEDS", "parse_set_pairs", "parse_seeds", "catalogue_sha256",
           "fitted_by_experiment", "run_seeds"]

#: The seeds of a run unless ``--seeds`` says otherwise.
DEFAULT_SEEDS = (0, 1, 2)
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


@dataclass
class SessionResult:
    exit_code: int
    run_dir: Path
    document: dict
    outcomes: list[Outcome]
    regressions: list[dict]
    failures: list
    baseline: dict | None = None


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


def parse_seeds(text: str | None, seed: int | None = None) -> tuple[int, ...]:
    """``--seeds``: a count (``3`` → 0, 1, 2) or a list (``0,5,7``); ``--seed N`` → (N,).

    Seeds are non-negative integers without repeats.
    """
    if seed is not None and text is not None:
        raise InputError("give --seed or --seeds, not both", key="--seeds")
    if seed is not None:
        values = (seed,)
    elif text is None:
        return DEFAULT_SEEDS
    else:
        parts = [p.strip() for p in str(text).split(",") if p.strip()]
        try:
            numbers = [int(p) for p in parts]
        except ValueError:
            raise InputError(f"--seeds takes a count or a comma list of integers, got {text!r}",
                             key="--seeds") from None
        if len(numbers) == 1 and "," not in str(text):
            if numbers[0] < 1:
                raise InputError(f"--seeds count must be at least 1, got {numbers[0]}",
                                 key="--seeds")
            return tuple(range(numbers[0]))
        values = tuple(numbers)
    if not values or any(v < 0 for v in values) or len(set(values)) != len(values):
        raise InputError(f"seeds must be distinct non-negative integers, got {list(values)}",
                         key="--seeds")
    return values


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
            import difflib

            hints = [f"{m!r} (did you mean {g[0]!r}?)" if (g := difflib.get_close_matches(
                m, catalogue.ids(), n=1)) else repr(m) for m in missing]
            raise InputError(f"unknown experiment id(s) {', '.join(hints)}; known: "
                             f"{', '.join(catalogue.ids())}", file=str(catalogue.directory),
                             key="ID")
        return tuple(catalogue.get(i) for i in options.ids)
    chosen = catalogue.select(options.pattern)
    if not chosen:
        raise InputError(f"-k {options.pattern!r} selects no experiment",
                         file=str(catalogue.directory), key="-k")
    return chosen


def _baseline(options: SessionOptions, rig_file_sha: str, catalogue_sha: str, seeds):
    if options.baseline == "none":
        return None, {}
    if options.baseline:
        path = Path(options.baseline)
        if not path.is_file():
            raise InputError("baseline results.json not found", file=str(path), key="--baseline")
        try:
            return store.baseline_from_results(path)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise InputError(f"not a results.json of schema 2: {exc}", file=str(path),
                             key="--baseline") from None
    if options.history is None:
        return None, {}
    return store.baseline_from_history(options.history, rig_file_sha256=rig_file_sha,
                                       catalogue_sha256=catalogue_sha, seeds=seeds)


def fitted_by_experiment(experiments, rig) -> dict[str, dict[str, tuple[str, ...]]]:
    """experiment id -> {figure: rig and environment keys chosen with it}.

    ``rig``: the twin's rig file, or an adapter (only the simulated rigs' values -- the twin's,
    the servo-valve rig's and its bench's -- were chosen with figures; an FMU or a real rig's
    recordings predict or measure every figure)."""
    from hilqual.environments.base import REFERENCE_DIR, fitted_figures
    from hilqual.environments.dispatch import ENVIRONMENTS

    if hasattr(rig, "kind"):
        if rig.kind not in ("twin", "servo_valve"):  # the simulated rigs' values were chosen
            return {exp.id: {} for exp in experiments}
        rig = rig.parameters
    rig_fitted = rig.fitted_figures()
    out = {}
    for exp in experiments:
        merged = {k: tuple(v) for k, v in rig_fitted.items()}
        if exp.environment is not None:
            cls = ENVIRONMENTS[exp.environment.kind]
            env = fitted_figures(REFERENCE_DIR / cls.defaults_file, cls.sections,
                                 overridden=set(exp.environment.parameters))
            for figure, keys in env.items():
                merged[figure] = merged.get(figure, ()) + keys
        out[exp.id] = merged
    return out


def run_seeds(adapter, seeds: Sequence[int]) -> tuple[int, ...]:
    """The seeds a run uses on ``adapter``: all of them, but one for recorded runs (a
    recording is what it is; its noise cannot be drawn again)."""
    return tuple(seeds) if adapter.kind != "recorded" else tuple(seeds)[:1]


def _run_dir(options: SessionOptions, run_id: str) -> Path:
    return Path(options.out) if options.out else Path("reports") / run_id


def _rig_file_sha256(adapter) -> str:
    """What a baseline must share: the twin's rig file as written, an FMU (its file), or the
    recordings of a trace folder (every file's hash)."""
    described = adapter.describe()
    if adapter.kind == "twin":
        return file_sha256(adapter.parameters.file)
    if adapter.kind == "recorded":
        digest = hashlib.sha256(described.get("sha256", "").encode())
        for name, entry in sorted(described.get("traces", {}).items()):
            digest.update(f"{name}:{entry['sha256']}".encode())
        return digest.hexdigest()
    return described.get("sha256", "")


def _rig_info(adapter, rig_file_sha: str, overrides: dict) -> dict:
    """results.json's ``rig``: what ran, its hashes, and (the twin) every parameter."""
    described = adapter.describe()
    rig = adapter.parameters
    info = {"name": described.get("name", rig.name), "sha256": rig.sha256,
            "file": described.get("file", str(rig.file)), "file_sha256": rig_file_sha,
            "overrides": overrides, "adapter": adapter.kind,
            "description": described.get("description") or "",
            "parameters": _rig_parameters(rig) if adapter.kind == "twin" else []}
    if adapter.kind == "twin":
        info["description"] = f"the simulated rig of {Path(rig.file).name}"
    if "traces" in described:
        info["traces"] = described["traces"]
    return info


def _citations(task_results) -> list[dict]:
    """The sources the models and metrics that ran registered (hilqual.citations)."""
    from hilqual import citations

    return citations.entries(key for r in task_results for key in r.citations)


def _add_references(document: dict, run_dir: Path) -> None:
    """The real-backhoe features and reference-trace comparisons of the run (the report only
    reads them)."""
    import pandas as pd

    from hilqual import citations
    from hilqual.qualify.comparison import reference_comparisons
    from hilqual.qualify.features import evaluate_features
    from hilqual.suite.results import clean

    def trace_of(experiment_id: str):
        entry = next((e for e in document["experiments"] if e["id"] == experiment_id), None)
        path = run_dir / entry["trace"] if entry and entry.get("trace") else None
        return pd.read_csv(path) if path is not None and path.is_file() else None

    features = evaluate_features(document["experiments"])
    health = {e["id"]: e for e in document["experiments"]}
    for record in features:  # a feature read off an unhealthy run is an error, as a criterion
        exp = health.get(record["experiment"])
        if exp and not exp.get("expected_unfit") and exp["health"]["verdict"] != "pass":
            record["verdict"], record["note"] = "error", exp["health"]["reason"]
    document["reference_features"] = clean(features)
    document["reference_comparisons"] = clean(reference_comparisons(document["experiments"], trace_of))
    if document["reference_features"]:
        document["citations"] += [e for e in citations.entries(["DeereBackhoe2005"])
                                  if e not in document["citations"]]


def _rig_parameters(rig) -> list[dict]:
    from hilqual.rig.params import RIG_SCHEMA

    return [{"key": f"{section}.{key}", "value": rig.values[section][key], "unit": spec.unit,
             "text": rig.texts[f"{section}.{key}"], "source": rig.sources[f"{section}.{key}"],
             "fitted_to": list(rig.fitted_to.get(f"{section}.{key}", ()))}
            for section, specs in RIG_SCHEMA.items() for key, spec in specs.items()]


@contextlib.contextmanager
def _signals_blocked():
    """Hold SIGINT/SIGTERM while the results and the history are written."""
    mask = {signal.SIGINT, signal.SIGTERM}
    if hasattr(signal, "pthread_sigmask"):
        old = signal.pthread_sigmask(signal.SIG_BLOCK, mask)
        try:
            yield
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
    else:  # pragma: no cover - non-POSIX
        yield


def _sigterm_as_interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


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


def _plan(options: SessionOptions) -> _Plan:
    """Load and check the figures, the catalogue, the rig, the overrides and the baseline."""
    figures_file = Path(options.figures) if options.figures else FIGURES_FILE
    figures = load_figures(figures_file)
    catalogue = load_catalogue(options.catalogue, figures=figures)
    experiments = _select(catalogue, options)
    rig_spec = options.rig or str(experiments[0].rig_path)
    base = make_adapter(rig_spec)
    rig_overrides, exp_overrides = split_overrides(options.sets)
    adapter = make_adapter(rig_spec, overrides=rig_overrides) if rig_overrides else base
    seeds = run_seeds(adapter, options.seeds)
    run_id = _run_id()
    run_dir = _run_dir(options, run_id)
    tasks = plan_tasks(experiments, rig_path=options.rig, rig_overrides=rig_overrides,
                       experiment_overrides=exp_overrides, seeds=seeds,
                       traces_dir=run_dir / "traces", figures=figures)
    rig_file_sha = _rig_file_sha256(adapter)
    catalogue_sha = catalogue_sha256(catalogue.experiments, figures_file)
    baseline, baseline_values = _baseline(options, rig_file_sha, catalogue_sha, seeds)
    info = {"directory": str(catalogue.directory), "sha256": catalogue_sha,
            "figures": str(figures_file), "partial": len(experiments) != len(catalogue),
            "selection": options.pattern or (" ".join(options.ids) if options.ids else None),
            "experiments": [e.id for e in experiments]}
    return _Plan(options, figures, figures_file, experiments, info, adapter, rig_overrides,
                 seeds, run_id, run_dir, tasks, rig_file_sha, baseline, baseline_values)


def _execute(plan: _Plan, progress) -> list:
    """Calibrate the twin once, then run every task on the executor."""
    if plan.adapter.kind == "twin":
        for path, overrides in sorted({(t.rig_path, tuple(sorted(t.rig_overrides.items())))
                                       for t in plan.tasks}):
            prepare_rig(path, dict(overrides))
    done = [0]

    def _tick(task, result):
        done[0] += 1
        if progress:
            progress(task, result, done[0], len(plan.tasks))

    return run_tasks(plan.tasks, jobs=max(1, plan.options.jobs), progress=_tick,
                     scheduler=plan.options.scheduler)


def _document(plan: _Plan, task_results, started_at: str):
    """Evaluate the runs: outcomes, regressions, the gate's count, the results.json document."""
    options = plan.options
    outcomes = evaluate_experiments(plan.experiments, task_results, plan.figures, seeds=plan.seeds,
                                    fitted=fitted_by_experiment(plan.experiments, plan.adapter),
                                    strict=options.strict)
    regressions = find_regressions(outcomes, plan.baseline_values, plan.figures)
    counted = gate_failures(outcomes)
    exit_code = EXIT_FAIL if counted or regressions else EXIT_OK
    document = results_io.build_results(
        outcomes, run_id=plan.run_id, started_at=started_at, finished_at=_now(),
        seeds=plan.seeds, rig=_rig_info(plan.adapter, plan.rig_file_sha, plan.rig_overrides),
        catalogue=plan.catalogue, version=__version__, run_dir=plan.run_dir,
        regressions=regressions, counted=counted, baseline=plan.baseline,
        strict=options.strict, exit_code=exit_code, citations=_citations(task_results))
    _add_references(document, plan.run_dir)
    return SessionResult(exit_code, plan.run_dir, document, outcomes, regressions, counted,
                         plan.baseline)


def run_session(options: SessionOptions,
                progress: Callable[[Any, Any, int, int], None] | None = None) -> SessionResult:
    """Validate, run, evaluate and write one run; returns the exit code and the document."""
    plan = _plan(options)
    started_at = _now()
    previous = signal.signal(signal.SIGTERM, _sigterm_as_interrupt)
    try:
        result = _document(plan, _execute(plan, progress), started_at)
        with _signals_blocked():
            results_io.write_junit(result.document, plan.run_dir)
            results_io.write_results(result.document, plan.run_dir)
            if options.record and options.history is not None:
                store.record_run(options.history, result.document, finished_at=_now(),
                                 exit_code=result.exit_code)
    finally:
        signal.signal(signal.SIGTERM, previous)
    return result


def environment_is_ci() -> bool:
    """Plain output: not a terminal, or a CI environment variable set."""
    return not sys.stderr.isatty() or bool(os.environ.get("CI"))
