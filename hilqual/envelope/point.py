"""One point of the envelope map on one rig at one seed, run where a worker runs it.

:func:`run_point` is a plain function of two picklable values (a :class:`PointContext` and a
:class:`PointItem`), so the executors (:mod:`hilqual.executors`: in-process, a local pool,
Dask) run it alike.  It runs the template experiment with the point's overrides through the
suite's one run path (:func:`hilqual.suite.runner.run_experiment`: trace, metrics, H1) and
compares the rig's port pressures with the same environment behind an ideal actuator
(:func:`hilqual.sizing.ideal.simulate_ideal`: the valve feeding the cylinder's chambers,
exactly the flows the environment asks for) with :func:`hilqual.metrics.tracking_error`.
It returns a small record; a run the rig cannot make is recorded, never raised.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["PointContext", "PointItem", "PointResult", "run_point"]


@dataclass(frozen=True)
class PointContext:
    """What every point shares: the template experiment's file and the tracking metrics."""

    experiment: str
    tracking_metrics: tuple[str, ...]
    window: tuple[float, float]


@dataclass(frozen=True)
class PointItem:
    rig: str
    point: int
    seed: int
    run_seed: int
    overrides: Any


@dataclass
class PointResult:
    """What one rig did at one point and seed (plain values)."""

    rig: str
    point: int
    run_seed: int
    tracking_metric: str | None = None
    tracking_nrmse_pct: float = math.nan
    pressure_nrmse_pct: float = math.nan
    health: bool = False
    problems: list = field(default_factory=list)
    problem: Any = None  # the first HealthProblem (H1's reason, for the verdicts)
    error: str | None = None
    wall_s: float = 0.0


_ADAPTERS: dict[str, Any] = {}


def _adapter(rig: str):
    from hilqual.adapters import make_adapter

    if rig not in _ADAPTERS:
        _ADAPTERS[rig] = make_adapter(rig)
    return _ADAPTERS[rig]


#: the ideal emulation puts the cylinder's chambers at the valve's ports, where the rigs'
#: transducers sit and the environment reads its pressures: no line between them
_AT_THE_PORTS = {"hose.line_laminar_resistance": "0 Pa*s/m^3",
                 "hose.line_turbulent_coefficient": "0 Pa*s^2/m^6"}


def _ideal_pressures(experiment, adapter) -> tuple[np.ndarray, np.ndarray]:
    """The chambers' pressures [Pa] of the experiment's cylinder behind an ideal actuator:
    the bench's valve, the hose's oil as the chambers' volume, the chambers at the ports."""
    from hilqual.catalogue.scenario import build_scenario
    from hilqual.sizing.ideal import physical_environment, simulate_ideal

    bench = getattr(adapter, "rig", None)
    bench = (getattr(bench, "bench", None) or adapter.parameters).with_overrides(_AT_THE_PORTS)
    scenario = build_scenario(experiment, bench)
    environment = physical_environment(experiment.environment.kind,
                                       experiment.environment.parameters, bench)
    ideal = simulate_ideal(environment, np.asarray(scenario.valve_command, float), bench,
                           oil_temperature_c=scenario.initial_temperature_c)
    return ideal["pressure_a_pa"].to_numpy(), ideal["pressure_b_pa"].to_numpy()


def _pressure_nrmse(trace, ideal, window) -> float:
    """The worse port's NRMSE [%] of the rig's port pressure (the true one, at the
    transducer) against the ideal chamber's."""
    from hilqual.metrics import tracking_error

    t = trace["time_s"].to_numpy()
    worst = math.nan
    for port, reference in zip("ab", ideal):
        n = min(t.size, reference.size)
        result = tracking_error(t[:n], reference[:n], trace[f"pressure_true_{port}_pa"].to_numpy()[:n],
                                window=window)
        if math.isfinite(result.nrmse_pct):
            worst = result.nrmse_pct if math.isnan(worst) else max(worst, result.nrmse_pct)
    return worst


def run_point(context: PointContext, item: PointItem) -> PointResult:
    """Run one rig at one point and seed (see the module docstring)."""
    from hilqual.catalogue.loader import load_experiment
    from hilqual.errors import failure_text
    from hilqual.suite.runner import run_experiment

    start = time.perf_counter()
    result = PointResult(item.rig, item.point, item.run_seed)
    try:
        experiment = load_experiment(context.experiment, overrides=item.overrides)
        adapter = _adapter(item.rig)
        run = run_experiment(experiment, adapter, seed=item.seed)
        for name in context.tracking_metrics:
            value = run.metrics[name].value
            if math.isfinite(value):
                result.tracking_metric, result.tracking_nrmse_pct = name, float(value)
                break
        result.health = bool(run.health.passed)
        result.problems = [(p.check, p.signal) for p in run.health.problems]
        result.problem = run.health.problems[0] if run.health.problems else None
        result.pressure_nrmse_pct = _pressure_nrmse(
            run.trace, _ideal_pressures(experiment, adapter), context.window)
    except Exception as exc:  # noqa: BLE001 - one point's failure must not end the map
        result.error = failure_text(exc)
    result.wall_s = time.perf_counter() - start
    return result
