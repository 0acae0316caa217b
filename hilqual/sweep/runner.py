"""A sweep end to end: validate → connect → stream samples to SQLite → summarise → plot.

:func:`prepare_sweep` validates everything first — the spec, the experiment, each
parameter key, the distributions' bounds against the rig's own bounds, a dry build of
sample 0 — and only then :func:`run_sweep` connects to the executor and creates the output
folder, so a bad input or an unreachable scheduler leaves nothing behind.  Samples already
in ``<out>/samples.sqlite`` (same fingerprint) are skipped: an interrupted sweep, run again,
computes only what is missing.  The samples run as a :class:`SweepStudy` through the one
study path (:func:`hilqual.suite.study.run_study`).
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from hilqual import __version__
from hilqual.errors import InputError, SimulationError, did_you_mean
from hilqual import store, timings
from hilqual.sweep.sampling import draw_sample
from hilqual.sweep.spec import Grid, SweepSpec
from hilqual.rig.params import split_overrides
from hilqual.suite.study import Study, run_study
from hilqual.sweep.task import SampleResult, SweepContext, SweepCriterion, run_sample
from hilqual.paths import DEFAULT_CATALOGUE as CATALOGUE_DIR

__all__ = ["PreparedSweep", "SweepRun", "SweepStudy", "prepare_sweep", "run_sweep",
           "resolve_experiment"]


@dataclass(frozen=True)
class PreparedSweep:
    spec: SweepSpec
    experiment_id: str
    context: SweepContext
    fingerprint: str
    base_seed: int
    #: a sampled value's text is answered by pint itself (its unit is not a plain factor)
    samples_need_pint: bool = False


@dataclass
class SweepRun:
    """What :func:`run_sweep` did."""

    out: Path
    total: int
    computed: int
    skipped: int
    errors: int
    wall_s: float
    executor: str
    summary: dict


def resolve_experiment(name: str, spec_file: str | None) -> Path:
    """An experiment id of the bundled catalogue, or a path (relative to the spec file)."""
    candidates = [Path(name)]
    if spec_file and spec_file != "<mapping>":
        candidates.append(Path(spec_file).parent / name)
    for path in candidates:
        if path.suffix == ".toml" and path.is_file():
            return path.resolve()
    matches = sorted(CATALOGUE_DIR.glob(f"{name}.toml")) or \
        [p for p in sorted(CATALOGUE_DIR.glob("*.toml")) if p.stem.startswith(name + "-")]
    if len(matches) == 1:
        return matches[0].resolve()
    raise InputError(f"unknown experiment {name!r}: not a file and not an id of "
                     f"{CATALOGUE_DIR}", file=spec_file, key="experiment")


def _check_keys(spec: SweepSpec, raw_experiment: dict) -> None:
    from hilqual.rig import RIG_SCHEMA

    for key, distribution in spec.parameters.items():
        where = f"parameters.{key}"
        if key.startswith("rig."):
            section, _, name = key[4:].partition(".")
            if section not in RIG_SCHEMA or name not in RIG_SCHEMA[section]:
                keys = [f"rig.{s}.{k}" for s, names in RIG_SCHEMA.items() for k in names]
                hint = did_you_mean(key, keys, cutoff=0.5)
                hint += " " if hint else ""
                listed = (f"the keys of [{section}]: {', '.join(RIG_SCHEMA[section])}"
                          if section in RIG_SCHEMA else f"sections: {', '.join(RIG_SCHEMA)}")
                raise InputError(f"unknown parameter: not a rig value; {hint}{listed} "
                                 "(dotted keys of hilqual.rig.RIG_SCHEMA, e.g. "
                                 "rig.hose.bulk_modulus)", file=spec.source, key=where)
            continue
        if key in ("setup.oil_temperature", "setup.supply_flow", "duration", "seed"):
            continue  # optional experiment values with defaults
        value = raw_experiment
        for part in key.split("."):
            if not isinstance(value, dict) or part not in value:
                hint = did_you_mean(part, value if isinstance(value, dict) else [])
                hint = f" ({hint})" if hint else ""
                raise InputError(f"unknown parameter: names no value of the experiment file"
                                 f"{hint} (rig values start with 'rig.')", file=spec.source,
                                 key=where)
            value = value[part]


def _edge_overrides(spec: SweepSpec) -> list[tuple[str, dict]]:
    """Single-parameter overrides at each finite bound and each grid value (checked early)."""
    edges = []
    for key, distribution in spec.parameters.items():
        if isinstance(distribution, Grid):
            edges += [(key, {key: value}) for value in distribution.grid]
            continue
        for bound in (distribution.low, distribution.high):
            if bound is not None:
                edges.append((key, {key: f"{bound!r} {distribution.unit}"}))
    return edges


def _validate_overrides(spec, source: Path, figures, rig, overrides: dict, key: str) -> None:
    from hilqual.catalogue.loader import load_experiment

    rig_part, experiment_part = split_overrides(overrides)
    try:
        if rig_part:
            rig.with_overrides(rig_part)
        if experiment_part:
            load_experiment(source, figures=figures, overrides=experiment_part)
    except InputError as exc:
        raise InputError(f"the distribution reaches a value the experiment or rig rejects: "
                         f"{exc}", file=spec.source, key=key) from None


def _criteria(spec: SweepSpec, experiment, figures) -> tuple[SweepCriterion, ...]:
    from hilqual.catalogue.loader import resolve_criteria
    from hilqual.qualify.criteria import Approx, AtLeast, AtMost, Between
    from hilqual.qualify.figures import parse_band

    found: list[SweepCriterion] = []
    names: set[str] = set()

    def add(name, metric, kind, band, figure=""):
        unique, n = name, 2
        while unique in names:
            unique, n = f"{name}#{n}", n + 1
        names.add(unique)
        found.append(SweepCriterion(unique, metric, kind, band, figure))

    for rc in resolve_criteria(experiment, figures):
        # trends, sweep-point and cross-experiment checks have no per-sample meaning
        if isinstance(rc.band, (Approx, Between, AtLeast, AtMost)) and rc.check.at is None:
            add(f"{rc.figure}:{rc.metric}", rc.metric, rc.kind, rc.band, rc.figure)
    metrics = {m.name for m in experiment.metrics}
    for n, criterion in enumerate(spec.criteria):
        key = f"criteria[{n}]"
        if criterion.metric not in metrics:
            raise InputError(f"metric {criterion.metric!r} is not measured by the experiment "
                             f"(its metrics: {sorted(metrics)})", file=spec.source,
                             key=f"{key}.metric")
        try:
            band = parse_band(criterion.band)
        except ValueError as exc:
            raise InputError(str(exc), file=spec.source, key=f"{key}.band") from None
        if not isinstance(band, (Approx, Between, AtLeast, AtMost)):
            raise InputError("a sweep criterion is an interval band (approx, between, "
                             "at_least, at_most)", file=spec.source, key=f"{key}.band")
        add(criterion.name or f"sweep:{criterion.metric}", criterion.metric, criterion.kind,
            band)
    return tuple(found)


def _fingerprint(spec: SweepSpec, experiment_source: Path, rig_path: Path) -> str:
    dumped = spec.model_dump(mode="json", exclude={"source", "title", "notes"})
    if not spec.grid_keys:
        dumped.pop("samples")  # pure Monte Carlo: sample i is the same for any count
    digest = hashlib.sha256(json.dumps(dumped, sort_keys=True).encode())
    digest.update(experiment_source.read_bytes())
    digest.update(rig_path.read_bytes())
    digest.update(__version__.encode())
    return digest.hexdigest()


def prepare_sweep(spec: SweepSpec, *, figures_path: str | None = None,
                  keep_traces_in: Path | None = None) -> PreparedSweep:
    """Validate the sweep and build the shared context (calibrates the nominal rig once)."""
    import tomllib

    from hilqual.catalogue.loader import load_experiment
    from hilqual.qualify.figures import load_figures
    from hilqual.rig import calibrated_tables, load_rig
    from hilqual.units import texts_answered_alone

    source = resolve_experiment(spec.experiment, spec.source)
    figures = load_figures(figures_path)
    experiment = load_experiment(source, figures=figures)
    raw = tomllib.loads(source.read_text(encoding="utf-8"))
    _check_keys(spec, raw)
    rig_path = Path(experiment.rig_path)
    rig = load_rig(rig_path)
    for key, overrides in _edge_overrides(spec):
        _validate_overrides(spec, source, figures, rig, overrides, f"parameters.{key}")
    alone = texts_answered_alone()
    _validate_overrides(spec, source, figures, rig, draw_sample(spec, 0).overrides, "parameters")
    samples_need_pint = texts_answered_alone() > alone
    criteria = _criteria(spec, experiment, figures)
    fingerprint = _fingerprint(spec, source, rig_path)
    context = SweepContext(
        experiment_source=str(source), figures_path=figures_path, rig_path=str(rig_path),
        tables=calibrated_tables(rig), criteria=criteria,
        traces_dir=None if keep_traces_in is None else str(keep_traces_in),
        fingerprint=fingerprint,
        tables_per_sample=spec.tables == "per_sample")
    return PreparedSweep(spec, experiment.id, context, fingerprint,
                         int(experiment.seed) + spec.seed_offset, samples_need_pint)


def default_out(spec: SweepSpec) -> Path:
    stem = Path(spec.source).stem if spec.source != "<mapping>" else "sweep"
    return Path("reports") / "sweeps" / stem


class SweepStudy(Study):
    """The samples of a sweep not yet in its store (``done``), each written to
    ``samples.sqlite`` as it finishes (:func:`hilqual.suite.study.run_study`: on an
    interruption the rows received are committed before it propagates).  Every sample runs
    on the nominal rig, prepared once; :meth:`evaluate` gives (computed, errors)."""

    def __init__(self, prepared: PreparedSweep, connection, done: set[int], progress,
                 on_first: Callable[[], None] | None = None):
        self.prepared, self.done, self.progress = prepared, done, progress
        self.writer = store.SampleWriter(connection)
        self.computed = self.errors = 0
        self.on_first = on_first

    def plan(self) -> list:
        spec = self.prepared.spec
        return [draw_sample(spec, i, self.prepared.base_seed) for i in range(spec.total_samples)
                if i not in self.done]

    def work(self):
        return run_sample, self.prepared.context

    def rig_key(self, sample) -> tuple[str, tuple]:
        return (self.prepared.context.rig_path, ())

    def preparing(self, key) -> str | None:
        from hilqual.adapters import make_adapter

        return make_adapter(key[0]).preparing

    def failed(self, sample, why: str):
        """Nothing is written for it: the sweep stops, and run again computes the sample."""
        raise SimulationError(f"sample {sample.index} of the sweep: {why}")

    def record(self, index: int, sample, result: SampleResult) -> None:
        if self.on_first is not None:  # the first result: every pool worker is running
            self.on_first, on_first = None, self.on_first
            on_first()
        self.writer.add(result)
        self.computed += 1
        self.errors += result.error is not None
        if self.progress:
            self.progress(len(self.done) + self.computed, self.prepared.spec.total_samples)

    def close(self) -> None:
        self.writer.flush()

    def evaluate(self) -> tuple[int, int]:
        return self.computed, self.errors


class _ImportAhead:
    """Import what the sweep needs after its samples (the summary's scipy.stats, matplotlib for
    the plots, the page) on a thread of this process while the pool's workers compute: the
    import then shares the cores with them instead of running alone after the samples.

    Started on the first result (:meth:`SweepStudy.record`: every worker of the pool has been
    forked by then, so no fork happens during an import) and joined before anything forks
    again; an import that fails here fails again, with its error, where it is used.  The
    objects made so far (the engine's, the rig's) are frozen out of the cyclic collector first
    (:func:`hilqual.sweep.collector.frozen_objects`): the imports' collections walked them all."""

    def __init__(self, plots: bool):
        self.plots, self.thread = plots, None

    def _run(self) -> None:
        from hilqual.sweep.collector import frozen_objects

        try:
            with frozen_objects():  # the engine, the rig: not walked again by the collector
                import hilqual.report.sweep  # noqa: F401
                import hilqual.sweep.analysis  # noqa: F401
                if self.plots:
                    from hilqual.sweep.plots import import_matplotlib

                    import_matplotlib()
        except Exception:  # noqa: BLE001 - raised again where the module is used
            pass

    def start(self) -> None:
        import threading

        self.thread = threading.Thread(target=self._run, name="hilqual-sweep-imports",
                                       daemon=True)
        self.thread.start()

    def join(self) -> None:
        if self.thread is not None:
            self.thread.join()


def warm_for_workers(prepared: PreparedSweep) -> None:
    """Do here, once, what each forked worker of a local pool would otherwise do first on its
    own (the engine is loaded by :meth:`SweepStudy.preparing`): import the oscillation fit's
    ``scipy.optimize``, and -- when a sampled value's text needs pint itself -- build pint's
    registry.

    A sampled number in a unit of a plain factor is that number times the factor, asked once
    (:func:`hilqual.units.quantity_problem`; the checks of the spec asked it here, and the
    workers inherit the answer).  A text in another unit (an offset unit converted, say
    ``degF`` to ``degC``) is asked of pint as a whole: a worker answers its samples' texts in
    the order it happens to get them, so the answers remembered on disk
    (:mod:`hilqual._units_pint`, keyed by the sequence of questions) miss and every worker
    would build the registry for itself; built here, each worker inherits it with the
    questions asked so far, as it would have replayed them.  The numbers do not change."""
    import scipy.optimize  # noqa: F401 - inherited by the workers

    if prepared.samples_need_pint:
        from hilqual._units_pint import registry

        registry()


def _check_out(out: Path) -> None:
    """The sweep folder can be written and holds no link where a sweep writes (InputError)."""
    from hilqual.fileio import output_folder_problem

    problem = output_folder_problem(out)
    if problem:
        raise InputError(f"the sweep folder {problem}", file=str(out), key="--out")
    for name in ("traces", "plots"):
        sub = out / name
        if sub.is_symlink() or (sub.exists() and not sub.is_dir()):
            raise InputError(f"{name}/ is a symbolic link or not a folder: a sweep writes only "
                             "into folders it creates; remove it", file=str(sub), key="--out")


def _write_meta(connection, spec: SweepSpec, prepared) -> None:
    """The sweep's identity in samples.sqlite (what a resumed sweep is checked against)."""
    store.write_meta(connection, {
        "fingerprint": prepared.fingerprint, "experiment": prepared.experiment_id,
        "spec": json.dumps(spec.model_dump(mode="json")), "hilqual_version": __version__,
        "parameters": json.dumps(list(spec.parameters)),
        "criteria": json.dumps([c.__dict__ | {"band": c.band.expected()}
                                for c in prepared.context.criteria])})


def run_sweep(spec: SweepSpec, out: Path | None = None, *, jobs: int = 1,
              scheduler: str | None = None, keep_traces: bool = False,
              figures_path: str | None = None, plots: bool = True,
              progress: Callable[[int, int], None] | None = None) -> SweepRun:
    """Run (or resume) a sweep and write ``samples.sqlite``, ``summary.json``, plots and
    ``sweep.html`` (:func:`hilqual.report.sweep.render_sweep_html`).

    ``progress(done, total)`` is called after each finished sample; ``progress.stage(text)``,
    when it has one, before the steps between (calibration, plots).
    """
    from hilqual._units_pint import unremembered
    from hilqual.executors import make_executor

    start = time.perf_counter()
    stage = getattr(progress, "stage", None) or (lambda text: None)
    out = Path(out) if out is not None else default_out(spec)
    _check_out(out)
    timed = f"sweep-prepare:{spec.experiment}"
    stage(f"checking the spec and calibrating the nominal rig of {spec.experiment} (cached; "
          f"{timings.estimate(timed, 'a first run here compiles the engine and calibrates')})")
    prepared = prepare_sweep(spec, figures_path=figures_path,
                             keep_traces_in=(out / "traces") if keep_traces else None)
    timings.record(timed, time.perf_counter() - start)
    store.check_fingerprint(out, prepared.fingerprint)
    executor = make_executor(jobs, scheduler)  # an unreachable scheduler raises here
    total = spec.total_samples
    try:
        connection = store.open_store(out)
        _write_meta(connection, spec, prepared)
        done = store.done_indices(connection)
        ahead = _ImportAhead(plots) if executor.name == "local" else None
        if executor.name == "local" and executor.workers > 1:
            warm_for_workers(prepared)
        with unremembered():   # the samples' values: no later process asks them again
            computed, errors = run_study(
                SweepStudy(prepared, connection, done, progress, ahead and ahead.start),
                executor=executor, stage=stage)
        if ahead is not None:
            ahead.join()
        from hilqual.sweep.analysis import summary_and_columns, write_summary

        summary, data = summary_and_columns(connection, spec, prepared)
        connection.close()
    finally:
        executor.close()
    write_summary(out, summary)
    stage(f"writing the plots and {out / 'sweep.html'}")
    if plots:
        from hilqual.sweep.plots import plot_summary

        plot_summary(out, summary, data=data)  # the columns read once
    from hilqual.report.sweep import render_sweep_html

    render_sweep_html(out, summary)
    return SweepRun(out, total, computed, len(done), errors, time.perf_counter() - start,
                    executor.name, summary)
