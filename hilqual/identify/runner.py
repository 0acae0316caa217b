"""An identification end to end: validate → search → identifiability → identified files → verdicts.

:func:`prepare_identification` validates everything first -- the spec, the figures, which
experiments carry the training and held-out figures, each parameter against its declaration,
the rig and environments at both ends of every range, the budget against one generation --
and only then :func:`run_identification` connects to the executor and creates the output
folder, so a bad input or an unreachable scheduler leaves nothing behind.  Evaluations already
in ``<out>/evaluations.sqlite`` with the same fingerprint are reused: an interrupted run, run
again, computes only what is missing and ends exactly where an uninterrupted run ends.
"""

from __future__ import annotations

import hashlib
import json
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from hilqual import __version__
from hilqual.errors import InputError
from hilqual.identify import store
from hilqual.identify.evaluate import IdentifyContext
from hilqual.identify.objective import HEALTH_FIGURE
from hilqual.identify.optimise import BatchEvaluator, cma_popsize, cma_search, de_population, de_search
from hilqual.identify.parameters import Parameter, resolve_parameters, split_overrides
from hilqual.identify.spec import IdentifySpec

__all__ = ["PreparedIdentification", "IdentifyRun", "prepare_identification",
           "run_identification", "default_out"]


@dataclass(frozen=True)
class PreparedIdentification:
    """A validated identification, ready to run."""

    spec: IdentifySpec
    parameters: tuple[Parameter, ...]
    figures_path: Path
    rig_path: Path
    training_experiments: tuple            # Experiments carrying a training figure
    held_out_experiments: tuple            # … a held-out figure (and not a training one)
    run_set: tuple                         # what each evaluation runs (training + referenced)
    context: IdentifyContext
    batch: int                             # evaluations per generation


@dataclass
class IdentifyRun:
    """What :func:`run_identification` did and found."""

    out: Path
    computed: int
    reused: int
    wall_s: float
    executor: str
    summary: dict = field(default_factory=dict)


def default_out(spec: IdentifySpec) -> Path:
    """``reports/identify-<id>/`` (the spec file's stem)."""
    return Path("reports") / f"identify-{spec.name}"


def _criteria_figures(path: Path) -> set[str]:
    """The figure ids an experiment file's criteria name (read without full validation)."""
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError):
        return set()
    return {c.get("figure") for c in raw.get("criteria", []) if isinstance(c, dict)}


def _catalogue_files(spec: IdentifySpec) -> list[Path]:
    from hilqual.paths import DEFAULT_CATALOGUE

    directory = spec.path(spec.catalogue) or DEFAULT_CATALOGUE
    if not directory.is_dir():
        raise InputError("catalogue directory does not exist", file=spec.source, key="catalogue")
    return sorted(directory.glob("*.toml"))


def _experiments_for(spec: IdentifySpec, figures, files: list[Path]) -> tuple[tuple, tuple, tuple]:
    """(training experiments, held-out experiments, run set of the evaluations)."""
    from hilqual.catalogue.loader import load_experiment, resolve_criteria
    from hilqual.qualify.criteria import GreaterThanReference, LessThanReference

    named = {path: _criteria_figures(path) for path in files}
    wanted = set(spec.training) | set(spec.held_out)
    loaded = {path: load_experiment(path, figures=figures) for path, ids in named.items()
              if ids & wanted}
    training = tuple(e for e in loaded.values() if _criteria_figures(e.source) & set(spec.training))
    held_out = tuple(e for e in loaded.values() if e not in training
                     and _criteria_figures(e.source) & set(spec.held_out))
    for role, ids, chosen in (("training", spec.training, training),
                              ("held_out", spec.held_out, training + held_out)):
        for n, figure in enumerate(ids):
            if figure == HEALTH_FIGURE:
                continue
            if figure not in figures:
                raise InputError(f"figure {figure!r} is not in {figures.source}",
                                 file=spec.source, key=f"{role}[{n}]")
            if not any(figure in _criteria_figures(e.source) for e in chosen):
                raise InputError(f"figure {figure!r}: no experiment of the catalogue has a "
                                 "criterion on it", file=spec.source, key=f"{role}[{n}]")
    run_set = list(training)
    for experiment in training:
        for rc in resolve_criteria(experiment, figures):
            if rc.figure in spec.training and isinstance(rc.band, (LessThanReference,
                                                                   GreaterThanReference)):
                reference = _reference_experiment(rc.band, files, figures)
                if reference is not None and reference.id not in {e.id for e in run_set}:
                    run_set.append(reference)
    return training, held_out, tuple(run_set)


def _reference_experiment(band, files: list[Path], figures):
    """The experiment the verdict code reads a reference band's metric from."""
    from hilqual.catalogue.loader import load_experiment

    found = []
    for path in files:
        if band.figure in _criteria_figures(path):
            experiment = load_experiment(path, figures=figures)
            if band.figure in experiment.figures and any(m.name == band.metric
                                                         for m in experiment.metrics):
                found.append(experiment)
    found.sort(key=lambda e: not e.id.startswith(band.figure + "-"))
    return found[0] if found else None


def _load_rig(spec: IdentifySpec, experiments):
    """The nominal rig: the spec's ``rig`` (a file beside the spec, a path or a rig name), or
    the one rig of the experiments."""
    from hilqual.errors import RigFileError
    from hilqual.rig import load_rig

    if spec.rig is not None:
        path = spec.path(spec.rig)
        try:
            return load_rig(path if path is not None and path.is_file() else spec.rig)
        except RigFileError as exc:
            raise InputError(str(exc), file=spec.source, key="rig") from None
    paths = {Path(e.rig_path).resolve() for e in experiments}
    if len(paths) != 1:
        raise InputError(f"the experiments use different rigs ({', '.join(sorted(map(str, paths)))}); "
                         "name one with rig = \"...\"", file=spec.source, key="rig")
    return load_rig(paths.pop())


def _check_edges(spec: IdentifySpec, parameters, rig, experiments, figures) -> None:
    """Every range end loads (rig loader; the environments that read it)."""
    from hilqual.catalogue.loader import load_experiment
    from hilqual.environments.dispatch import make_environment_on_rig
    from hilqual.identify.parameters import environment_overrides

    for p in parameters:
        for end in (p.low, p.high):
            rig_part, env_part = split_overrides([p], [end])
            try:
                if rig_part:
                    rig.with_overrides(rig_part)
                for experiment in experiments:
                    overrides = environment_overrides(experiment, env_part)
                    if overrides:
                        loaded = load_experiment(experiment.source, figures=figures,
                                                 overrides=overrides)
                        make_environment_on_rig(loaded.environment.kind,
                                                loaded.environment.parameters, rig,
                                                file=loaded.source)
            except InputError as exc:
                raise InputError(f"the range reaches a value the rig or an environment "
                                 f"rejects: {exc}", file=spec.source,
                                 key=f"parameters.{p.key}") from None


def _fingerprint(spec: IdentifySpec, parameters, rig_path: Path, figures_path: Path,
                 run_set) -> str:
    """What an evaluation's result depends on (store key): the parameters and ranges, the
    training figures and seeds, the rig, figures, experiment and environment files, and the
    hilqual source (a changed model or metric recomputes) -- not the budget, the optimiser,
    its seed or the held-out figures."""
    from hilqual.identify.parameters import environment_files

    described = {"parameters": [(p.key, p.low, p.high, p.scale) for p in parameters],
                 "training": list(spec.training), "seeds": list(spec.seeds),
                 "version": __version__}
    digest = hashlib.sha256(json.dumps(described, sort_keys=True).encode())
    for path in [rig_path, figures_path] + [Path(e.source) for e in run_set] + \
            sorted(p for p, _ in environment_files().values()):
        digest.update(Path(path).read_bytes())
    package = Path(__file__).resolve().parents[1]
    for path in sorted(package.rglob("*.py")):
        digest.update(str(path.relative_to(package)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def prepare_identification(spec: IdentifySpec) -> PreparedIdentification:
    """Validate the identification and build the shared context (calibrates the rig once).

    Raises
    ------
    InputError
        Anything wrong with the spec, the figures, the catalogue, the parameters or the
        budget (the message names the spec file and the key); nothing is written.
    """
    from hilqual.qualify.figures import FIGURES_FILE, load_figures
    from hilqual.rig import calibrated_tables

    figures_path = spec.path(spec.figures) or FIGURES_FILE
    if not figures_path.is_file():
        raise InputError("no such figures file", file=spec.source, key="figures")
    figures = load_figures(figures_path)
    training, held_out, run_set = _experiments_for(spec, figures, _catalogue_files(spec))
    rig = _load_rig(spec, training + held_out)
    rig_path = Path(rig.file)
    parameters = resolve_parameters(spec, rig)
    _check_edges(spec, parameters, rig, training + held_out, figures)
    n = len(parameters)
    batch = (cma_popsize(n, spec.popsize) if spec.optimiser == "cma"
             else de_population(n, spec.popsize))
    if spec.budget < batch:
        raise InputError(f"the budget {spec.budget} is below one generation of "
                         f"{spec.optimiser} ({batch} evaluations for {n} parameter(s))",
                         file=spec.source, key="budget")
    context = IdentifyContext(
        fingerprint=_fingerprint(spec, parameters, rig_path, figures_path, run_set),
        rig_path=str(rig_path), figures_path=str(figures_path),
        sources=tuple(str(e.source) for e in run_set), training=tuple(spec.training),
        seeds=tuple(spec.seeds), parameters=parameters, tables=calibrated_tables(rig))
    return PreparedIdentification(spec, parameters, figures_path, rig_path, training,
                                  held_out, run_set, context, batch)


def _search(prepared: PreparedIdentification, evaluator: BatchEvaluator):
    spec = prepared.spec
    x0 = [p.to_unit(p.prior) for p in prepared.parameters]
    if spec.optimiser == "cma":
        return cma_search(evaluator, x0, sigma0=spec.sigma0, budget=spec.budget,
                          seed=spec.seed, popsize=spec.popsize)
    return de_search(evaluator, x0, budget=spec.budget, seed=spec.seed, popsize=spec.popsize)


def _identifiability(prepared, evaluator, best_z):
    from hilqual.identify.identifiability import analyse, difference_points

    settings = prepared.spec.identifiability
    points = difference_points(best_z, settings.step)
    flat = [z for pair in points for z in pair]
    evaluations = evaluator.evaluate([best_z] + flat, "identifiability")
    best, rest = evaluations[0], evaluations[1:]
    pairs = [(rest[2 * i].terms, rest[2 * i + 1].terms) for i in range(len(points))]
    return analyse([p.key for p in prepared.parameters], best_z, best.terms, pairs,
                   step=settings.step, threshold=settings.determined_below)


def run_identification(spec: IdentifySpec, out: Path | None = None, *, jobs: int = 1,
                       scheduler: str | None = None,
                       progress: Callable[[int, int], None] | None = None,
                       verdict_jobs: int | None = None) -> IdentifyRun:
    """Run (or resume) an identification and write its folder (:mod:`hilqual.identify.outputs`).

    ``progress(computed, reused)`` is called after each evaluation.  ``verdict_jobs`` (default
    ``jobs``) is the number of local processes of the before/after suite runs (on
    ``scheduler`` when one is given).
    """
    from hilqual.identify.outputs import write_outputs
    from hilqual.executors import make_executor

    start = time.perf_counter()
    prepared = prepare_identification(spec)
    out = Path(out) if out is not None else default_out(spec)
    executor = make_executor(jobs, scheduler)  # an unreachable scheduler raises here
    try:
        connection = store.open_store(out)
        store.write_meta(connection, {"fingerprint": prepared.context.fingerprint,
                                      "spec": json.dumps(spec.model_dump(mode="json")),
                                      "hilqual_version": __version__})
        evaluator = BatchEvaluator(executor, prepared.context, connection, progress)
        prior = evaluator.evaluate([[p.to_unit(p.prior) for p in prepared.parameters]],
                                   "prior")[0]
        evaluator.history.clear()  # the budget and the convergence count the search only
        search = _search(prepared, evaluator)
        identifiability = _identifiability(prepared, evaluator, search.best_z)
        connection.close()
    finally:
        executor.close()
    summary = write_outputs(prepared, out, evaluator, search, identifiability, prior,
                            jobs=verdict_jobs or jobs, scheduler=scheduler)
    return IdentifyRun(out, evaluator.computed, evaluator.reused, time.perf_counter() - start,
                       executor.name, summary)
