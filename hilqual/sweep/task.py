"""One sample of a sweep, run where a worker runs it: overrides → trace → metrics → verdicts.

:func:`run_sample` is a plain function of two picklable values (a :class:`SweepContext`
shared by every sample and a :class:`~hilqual.sweep.sampling.Sample`), so a local process
pool and a Dask worker run the very same code.  It uses the suite's own pieces
(:func:`hilqual.catalogue.scenario.build_scenario`, :func:`hilqual.qualify.measure.measure`,
:func:`hilqual.qualify.criteria.evaluate`), so a sweep can run any catalogue experiment.

**Controller tables are those of the nominal rig.**  Every sample runs with the lookup
tables calibrated once on the nominal rig (``SweepContext.tables``), not recalibrated on the
sample's perturbed rig.  That is what a real lab does: the controllers' tables were made
once, on the rig as it was, and the uncertain bulk modulus, friction or hose volume are
what the rig really has, unknown to the tables.  (It is also what makes 1000 samples take
seconds rather than the ~1 s of a calibration each.)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hilqual.errors import failure_text
from hilqual.executors import per_run
from hilqual.sweep.sampling import Sample

__all__ = ["SweepCriterion", "SweepContext", "SampleResult", "run_sample"]


@dataclass(frozen=True)
class SweepCriterion:
    """A criterion evaluated on every sample: ``metric`` inside ``band``."""

    name: str
    metric: str
    kind: str
    band: Any
    figure: str = ""


@dataclass(frozen=True)
class SweepContext:
    """What every sample of one sweep shares (sent to each worker with each task).

    Attributes
    ----------
    experiment_source : str
        Path of the experiment TOML file.
    figures_path : str or None
        Reference figures file (None: the bundled one).
    rig_path : str
        The nominal rig file.
    tables : hilqual.rig.controllers.Tables
        Lookup tables calibrated on the nominal rig (see the module docstring).
    criteria : tuple of SweepCriterion
    traces_dir : str or None
        Where to write each sample's trace (``--keep-traces``), else None.
    fingerprint : str
        Identifies the sweep; workers key their per-process caches by it.
    tables_per_sample : bool
        Calibrate each sample's own rig instead of using ``tables`` (a design sweep).
    """

    experiment_source: str
    figures_path: str | None
    rig_path: str
    tables: Any
    criteria: tuple[SweepCriterion, ...]
    traces_dir: str | None
    fingerprint: str
    tables_per_sample: bool = False


@dataclass
class SampleResult:
    """What one sample measured (one row of the sweep's SQLite table)."""

    index: int
    grid_point: int
    noise_seed: int
    overrides: dict[str, Any]
    values: dict[str, float]
    metrics: dict[str, float | None] = field(default_factory=dict)
    reasons: dict[str, str] = field(default_factory=dict)
    verdicts: dict[str, str] = field(default_factory=dict)
    error: str | None = None
    wall_s: float = 0.0
    trace: str | None = None


def _shared(context: SweepContext) -> tuple:
    """(nominal rig, the experiment file's experiments by override
    (:class:`~hilqual.catalogue.variants.ExperimentVariants`), environment memo): loaded once
    per sweep and process (:func:`hilqual.executors.per_run`)."""
    def load() -> tuple:
        from hilqual.catalogue.index import read_toml
        from hilqual.catalogue.scenario import EnvironmentMemo
        from hilqual.catalogue.variants import ExperimentVariants
        from hilqual.qualify.figures import load_figures
        from hilqual.rig import load_rig
        from hilqual.sweep.memory import keep_freed_memory

        keep_freed_memory()  # every sample allocates the same large arrays again
        figures = load_figures(context.figures_path)
        data = read_toml(Path(context.experiment_source))
        return (load_rig(context.rig_path),
                ExperimentVariants(data, context.experiment_source, figures=figures),
                EnvironmentMemo())

    return per_run(context.fingerprint, load)


def _evaluate(context: SweepContext, result: SampleResult, health=None,
              unfit: bool = False) -> None:
    """Each criterion's verdict on the sample, under H1 as the suite judges it
    (:func:`hilqual.suite.verdicts.under_health`): a sample whose record is unhealthy (a limit
    cycle in its quiet re-run, a clipped sensor, ...) fails every criterion, with the reason."""
    from hilqual.qualify.criteria import evaluate
    from hilqual.suite.verdicts import under_health

    problem = health.problems[0] if health is not None and health.problems else None
    for criterion in context.criteria:
        value = result.metrics.get(criterion.metric)
        verdict = under_health(evaluate(criterion.band, math.nan if value is None else value,
                                        figure=criterion.figure or "sweep",
                                        metric=criterion.metric, kind=criterion.kind),
                               problem, unfit=unfit)
        result.verdicts[criterion.name] = verdict.verdict
        if verdict.verdict == "error" and problem is not None and not unfit:
            result.reasons.setdefault(criterion.metric, verdict.reason)


def run_sample(context: SweepContext, sample: Sample) -> SampleResult:
    """Run one sample.  A simulation or input problem of this sample is recorded, not raised."""
    from hilqual.rig.params import split_overrides
    from hilqual.suite.runner import run_experiment, write_trace

    start = time.perf_counter()
    result = SampleResult(sample.index, sample.grid_point, sample.noise_seed,
                          dict(sample.overrides), dict(sample.values))
    health, unfit = None, False
    try:
        nominal_rig, experiments, environments = _shared(context)
        rig_overrides, experiment_overrides = split_overrides(sample.overrides)
        rig = nominal_rig.with_overrides(rig_overrides)
        experiment = experiments(experiment_overrides)
        tables = context.tables
        if context.tables_per_sample:
            from hilqual.rig import calibrated_tables

            tables = calibrated_tables(rig)
        run = run_experiment(experiment, rig, seed=sample.noise_seed, tables=tables,
                             environment=environments(experiment, rig))
        health, unfit = run.health, experiment.expected_unfit is not None
        if context.traces_dir is not None:
            path = Path(context.traces_dir) / f"sample_{sample.index:06d}.csv"
            path.parent.mkdir(parents=True, exist_ok=True)
            write_trace(run.trace, path)  # the suite's CSV form: time_s first, 7 digits
            result.trace = str(path)
        for name, measurement in run.metrics.items():
            finite = math.isfinite(measurement.value)
            result.metrics[name] = float(measurement.value) if finite else None
            if measurement.reason:
                result.reasons[name] = measurement.reason
    except Exception as exc:  # noqa: BLE001 - one odd sample must not end a 1000-sample sweep
        # a failed fit, a singular matrix: recorded, counted in the summary's errors, and it
        # fails every criterion
        result.error = failure_text(exc)
    _evaluate(context, result, health, unfit)
    result.wall_s = time.perf_counter() - start
    return result
