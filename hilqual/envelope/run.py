"""Running the envelope map: every grid point on every rig, on the executors of ``--jobs``.

Each (rig, point, seed) is a :class:`~hilqual.envelope.point.PointItem`, a task of the
:class:`EnvelopeStudy` that :func:`hilqual.suite.study.run_study` runs (each rig prepared
once; :func:`~hilqual.envelope.point.run_point` on the workers: the suite's run path inside,
the same trace, metrics and H1 as ``hilqual run --rig``).

Verdicts at a point, over its seeds (:func:`point_verdict`), each by the suite's one rule
(a band at each seed, H1 over it, the seeds combined: :mod:`hilqual.suite.verdicts`):

- **qualifies** -- the map's rule: H1 holds and the rig's Q2-style tracking NRMSE (the
  first finite of the spec's ``tracking_metrics``) is at most ``nrmse_limit_pct``;
- tracking only -- the NRMSE part alone (where H1 is the only obstacle);
- tracking and pressure -- the NRMSE part and the rig's port pressures within the same limit
  of the cylinder's behind an ideal actuator, from the end of the valve's ramp (the mean
  flow set) to the end of the record (K2's "offset in pressures" is invisible to a
  flow-tracking NRMSE).

The better choice at a point (:func:`better_choice`) under each rule: the rig that meets it,
the one with the lower tracking NRMSE when several do, else "neither" -- or "beyond the
bench" where the environment's steady load exceeds ``load_pressure_limit``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from hilqual.envelope.point import PointContext, PointItem, PointResult, run_point
from hilqual.envelope.spec import EnvelopeSpec, GridPoint, grid_points
from hilqual.suite.study import Study, run_study

__all__ = ["plan", "EnvelopeStudy", "run_envelope", "point_verdict", "better_choice", "summarise",
           "SCHEMA", "RULES", "NEITHER", "BEYOND"]

SCHEMA = 1
NEITHER, BEYOND = "neither", "beyond the bench"
#: rule name -> what it asks (the summary's and the page's keys)
RULES = {"qualifies": "H1 and tracking NRMSE",
         "tracking": "tracking NRMSE only (H1 aside)",
         "tracking_and_pressure": "tracking NRMSE and pressures against an ideal actuator (H1 aside)"}


def _template(spec: EnvelopeSpec):
    from hilqual.adapters import make_adapter
    from hilqual.catalogue.loader import load_experiment
    from hilqual.catalogue.scenario import build_scenario
    from hilqual.errors import InputError

    harness = make_adapter(spec.rigs[0]).parameters
    experiment = load_experiment(spec.experiment_path())
    environment = build_scenario(experiment, harness).environment
    if environment is None or environment.name != "infinite_cylinder_pressure_to_flow":
        raise InputError("the envelope's template must be an infinite cylinder in "
                         "pressure-to-flow causality", file=spec.source, key="experiment")
    return harness, experiment, environment


def plan(spec: EnvelopeSpec) -> tuple[list[GridPoint], list[PointItem], PointContext]:
    """The grid, one item per rig, point and seed, and the shared context; every rig and
    every point's experiment is validated first (an InputError, nothing run)."""
    from hilqual.adapters import make_adapter
    from hilqual.catalogue.loader import load_experiment

    harness, experiment, environment = _template(spec)
    points = grid_points(spec, harness, environment)
    for rig in spec.rigs:
        make_adapter(rig)
    items = []
    for point in points:
        overrides = point.overrides(spec.valve)
        load_experiment(spec.experiment_path(), overrides=overrides)
        items += [PointItem(rig, point.index, int(experiment.seed) + seed, seed, overrides)
                  for rig in spec.rigs for seed in spec.seeds]
    # pressures are compared once the mean flow is set: its step and the end of the record
    window = (spec.valve.ramp_stop, experiment.duration)
    return points, items, PointContext(str(spec.experiment_path()), spec.tracking_metrics, window)


class EnvelopeStudy(Study):
    """Every rig at every point and seed (:func:`plan`), each rig prepared once;
    :meth:`evaluate` gives {(rig, point index): its results in seed order}.  A rig whose
    preparation fails, or a run a dead worker left, is an error result."""

    def __init__(self, spec: EnvelopeSpec, progress=None):
        self.points, self.items, self.context = plan(spec)
        self.progress, self.by_point = progress, {}

    def plan(self) -> list[PointItem]:
        return self.items

    def work(self):
        return run_point, self.context

    def rig_key(self, item: PointItem) -> tuple[str, tuple]:
        return (item.rig, ())

    def preparing(self, key) -> str | None:
        from hilqual.adapters import make_adapter

        return make_adapter(key[0]).preparing

    def failed(self, item: PointItem, why: str) -> PointResult:
        return PointResult(item.rig, item.point, item.run_seed, error=why)

    def record(self, index: int, item: PointItem, result: PointResult) -> None:
        self.by_point.setdefault((result.rig, result.point), []).append(result)
        if self.progress:
            self.progress(sum(map(len, self.by_point.values())), len(self.items))

    def evaluate(self) -> dict:
        for results in self.by_point.values():
            results.sort(key=lambda r: r.run_seed)  # completion order never reaches the verdicts
        return self.by_point


def _verdict(results, value_of, metric: str, limit: float, *, health: bool):
    """The one rule of every study over one rig's seeds at a point: the band ``≤ limit`` at
    each seed (:func:`hilqual.qualify.criteria.evaluate`), H1 over it when ``health``
    (:func:`hilqual.suite.verdicts.under_health`), the seeds combined
    (:func:`hilqual.suite.verdicts.combine_seeds`)."""
    from hilqual.metrics.health import HealthProblem
    from hilqual.qualify.criteria import AtMost, Verdict, evaluate
    from hilqual.suite.verdicts import combine_seeds, under_health

    band, seeds = AtMost(limit), []
    for r in results:
        if r.error:
            verdict = Verdict("envelope", metric, "requirement", band.expected(), None,
                              "error", r.error, None)
        else:
            verdict = evaluate(band, value_of(r), figure="envelope", metric=metric,
                               kind="requirement")
            if health and not r.health:
                problem = r.problem or HealthProblem("record", "", "not measured",
                                                     math.nan, math.nan)
                verdict = under_health(verdict, problem, unfit=False)
        seeds.append((r.run_seed, verdict))
    return combine_seeds(seeds) if seeds else None


def _passes(verdict) -> bool:
    return verdict is not None and verdict.verdict == "pass"


def point_verdict(results, spec: EnvelopeSpec, point: GridPoint) -> dict:
    """One rig at one point over its seeds: each rule's verdict, the worst NRMSEs, why not."""
    limit, reasons = spec.nrmse_limit_pct, []
    for r in results:
        if r.error:
            reasons.append(r.error)
            continue
        if not r.health:
            checks = sorted({f"{check} of {signal}" if signal else check for check, signal in r.problems})
            reasons.append(f"H1 ({', '.join(checks) or 'not measured'}) at seed {r.run_seed}")
        if not (math.isfinite(r.tracking_nrmse_pct) and r.tracking_nrmse_pct <= limit):
            reasons.append(f"tracking NRMSE {r.tracking_nrmse_pct:.3g} % > {limit:g} %"
                           if math.isfinite(r.tracking_nrmse_pct) else "tracking NRMSE not measured")
        if not (math.isfinite(r.pressure_nrmse_pct) and r.pressure_nrmse_pct <= limit):
            reasons.append(f"pressure NRMSE {r.pressure_nrmse_pct:.3g} % > {limit:g} %"
                           if math.isfinite(r.pressure_nrmse_pct) else "pressures not compared")
    tracking = _passes(_verdict(results, lambda r: r.tracking_nrmse_pct, "tracking_nrmse_pct",
                                limit, health=False))
    qualifies = _passes(_verdict(results, lambda r: r.tracking_nrmse_pct, "tracking_nrmse_pct",
                                 limit, health=True))
    pressure = tracking and _passes(_verdict(results, lambda r: r.pressure_nrmse_pct,
                                             "pressure_nrmse_pct", limit, health=False))
    ran = [r for r in results if not r.error]
    healthy = bool(ran) and len(ran) == len(results) and all(r.health for r in ran)

    def worst(name):
        values = [getattr(r, name) for r in ran]
        return max(values) if values and all(math.isfinite(v) for v in values) else None

    return {"qualifies": qualifies, "tracking": tracking,
            "tracking_and_pressure": pressure, "health": "pass" if healthy else "fail",
            "tracking_nrmse_pct": worst("tracking_nrmse_pct"),
            "pressure_nrmse_pct": worst("pressure_nrmse_pct"),
            "metric": next((r.tracking_metric for r in ran if r.tracking_metric), None),
            "not_emulated": any(r.error and "not emulated" in r.error for r in results),
            "reasons": reasons, "beyond_bench": point.load_pressure_pa > spec.load_pressure_limit}


def better_choice(verdicts: dict[str, dict], rule: str = "qualifies") -> str:
    """The rig to use at a point under ``rule``: the one that meets it (the lower tracking
    NRMSE when several do), else "neither" or "beyond the bench"."""
    good = [(v["tracking_nrmse_pct"], rig) for rig, v in verdicts.items() if v[rule]]
    if not good:
        return BEYOND if all(v["beyond_bench"] for v in verdicts.values()) else NEITHER
    return min(good)[1]


def _point_row(point: GridPoint, verdicts: dict) -> dict:
    from hilqual.units import pa_to_psi

    return {"index": point.index, "i_frequency": point.i_frequency, "i_flow": point.i_flow,
            "natural_frequency_hz": point.natural_frequency_hz, "mass_kg": point.mass_kg,
            "viscous_friction_n_s_m": point.friction_n_s_m,
            "mean_flow_l_min": point.mean_flow_m3_s * 6e4,
            "valve_commands_v": list(point.commands_v),
            "load_pressure_psi": float(pa_to_psi(point.load_pressure_pa)), "rigs": verdicts,
            "better": {rule: better_choice(verdicts, rule) for rule in RULES}}


def summarise(spec: EnvelopeSpec, points, by_point: dict, wall_s: float, executor: str) -> dict:
    """summary.json (schema 1): the grid, every point's verdicts, the maps, the counts."""
    from hilqual import __version__
    from hilqual.units import pa_to_psi

    rows = [_point_row(p, {rig: point_verdict(by_point[(rig, p.index)], spec, p)
                           for rig in spec.rigs}) for p in points]
    n_f = len(spec.natural_frequency)
    maps = {rule: {rig: [[r["rigs"][rig][rule] for r in rows if r["i_frequency"] == i]
                         for i in range(n_f)] for rig in spec.rigs} for rule in RULES}
    better = {rule: [[r["better"][rule] for r in rows if r["i_frequency"] == i] for i in range(n_f)]
              for rule in RULES}
    counts = {rule: {label: sum(r["better"][rule] == label for r in rows)
                     for label in (*spec.rigs, NEITHER, BEYOND)} for rule in RULES}
    return {"schema": SCHEMA, "hilqual_version": __version__, "title": spec.title,
            "spec": spec.source, "experiment": str(spec.experiment_path()),
            "rigs": list(spec.rigs), "seeds": list(spec.seeds), "rules": RULES,
            "nrmse_limit_pct": spec.nrmse_limit_pct, "tracking_metrics": list(spec.tracking_metrics),
            "damping_ratio": spec.damping_ratio, "flow_step_l_min": spec.flow_step * 6e4,
            "load_pressure_limit_psi": float(pa_to_psi(spec.load_pressure_limit)),
            "natural_frequency_hz": list(spec.natural_frequency),
            "mean_flow_l_min": [q * 6e4 for q in spec.mean_flow], "points": rows,
            "maps": maps, "better": better, "counts": counts,
            "runs": len(points) * len(spec.rigs) * len(spec.seeds), "wall_s": wall_s,
            "executor": executor}


def run_envelope(spec: EnvelopeSpec, out: Path, *, jobs: int = 1, scheduler: str | None = None,
                 progress=None) -> dict:
    """Run the map and write ``summary.json`` into ``out``; return the summary.

    ``progress(done, total)`` after each run.  Raises InputError (nothing run, nothing
    written) for a bad rig, a bad point or an unreachable scheduler.
    """
    import json

    from hilqual.executors import make_executor
    from hilqual.fileio import write_atomic

    start = time.perf_counter()
    study = EnvelopeStudy(spec, progress)
    executor = make_executor(1 if len(study.items) <= 1 else jobs, scheduler)
    try:
        by_point = run_study(study, executor=executor, stage=getattr(progress, "stage", None))
    finally:
        executor.close()
    summary = summarise(spec, study.points, by_point, time.perf_counter() - start, executor.name)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "summary.json", json.dumps(summary, indent=1))
    return summary
