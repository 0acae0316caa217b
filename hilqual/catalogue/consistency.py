"""The cross-key checks of one experiment: what no single section can check alone.

The id's figure prefix is one of its figures; a port in environment mode has an
``[environment]`` and an ``[environment]`` has such a port; a ``[bench]`` is on a speed or
pressure port with the regulated supply off; no signal names a time after the duration [s];
the metrics' columns are trace columns of the rig and the environment, their windows end
within the duration, the metrics they refer to are defined before them, their rig parameters
exist; the criteria's metrics and figures are the experiment's.  The loader turns each
problem into a :class:`~hilqual.errors.CatalogueError` naming its dotted key.
"""

from __future__ import annotations

from typing import Iterator

from hilqual.catalogue.experiment import Experiment
from hilqual.errors import did_you_mean
from hilqual.catalogue.metric_specs import MetricSpec

__all__ = ["consistency_problems", "trace_columns"]


def consistency_problems(experiment: Experiment) -> Iterator[tuple[str, str]]:
    """Cross-key problems of one experiment, as (dotted key, problem) pairs."""
    prefix = experiment.figure_prefix
    if experiment.figures and prefix not in experiment.figures:
        yield "id", (f"id begins with {prefix!r}, which is not in figures "
                     f"{list(experiment.figures)}")
    env_ports = [p for p in ("a", "b") if getattr(experiment.ports, p).mode == "environment"]
    if env_ports and experiment.environment is None:
        yield f"ports.{env_ports[0]}.mode", "mode 'environment' needs an [environment] table"
    if experiment.environment is not None and not env_ports:
        yield "environment", "an [environment] needs a port with mode = 'environment'"
    if experiment.bench is not None:
        yield from _bench_problems(experiment)
    for key, spec in experiment.signals().items():
        late = [t for t in spec.times() if t > experiment.duration]
        if late:
            yield key, (f"time {late[0]:g} s is after the end of the experiment "
                        f"(duration {experiment.duration:g} s)")
    yield from _metric_problems(experiment)
    yield from _baseline_problems(experiment)


def _baseline_problems(experiment: Experiment) -> Iterator[tuple[str, str]]:
    """The columns ``[trace_baseline]`` names must be trace columns."""
    known = trace_columns(experiment)
    given = experiment.trace_baseline
    for n, column in enumerate(given.signals or ()):
        if column not in known:
            yield f"trace_baseline.signals[{n}]", _column_problem(column, known)
    for column in given.value_tolerance:
        if column not in known:
            yield f"trace_baseline.value_tolerance.{column}", _column_problem(column, known)


def _bench_problems(experiment: Experiment) -> Iterator[tuple[str, str]]:
    """A bench replaces the valve on its port and the regulated supply (Fig. 12)."""
    bench = experiment.bench
    if getattr(experiment.ports, bench.port).mode == "environment":
        yield "bench.port", (f"port {bench.port!r} is an environment port; a bench feeds a "
                             "speed- or pressure-controlled motor")
    if experiment.setup.supply != "off":
        yield "setup.supply", ("a [bench] experiment runs on the bench circuit of Fig. 12 "
                               "(its own supply); set supply = \"off\"")
    if bench.regulated and bench.supply_pressure is None:
        yield "bench.regulated", ("a regulated bench valve needs the supply it throttles: "
                                  "give bench.supply_pressure")


def trace_columns(experiment: Experiment) -> tuple[str, ...]:
    """The trace columns an experiment's metrics may read: the rigs' (docs/CONTRACTS.md: the
    motor rig's and the servo-valve rig's; a rig without one gives "not provided") and its
    environment's signals (``env_`` prefix)."""
    from hilqual.rig.engine import TRACE_COLUMNS
    from hilqual.servovalve.engine import TRACE_COLUMNS as SERVO_COLUMNS

    columns = list(TRACE_COLUMNS) + [c for c in SERVO_COLUMNS if c not in TRACE_COLUMNS]
    if experiment.environment is not None:
        from hilqual.environments.dispatch import ENVIRONMENTS

        columns += [f"env_{name}" for name in ENVIRONMENTS[experiment.environment.kind].signal_names]
    return tuple(columns)


def _column_problem(column: str, known: tuple[str, ...]) -> str:
    hint = did_you_mean(column, known)
    hint += " " if hint else ""
    return f"no trace column {column!r}; {hint}columns: docs/CONTRACTS.md"


def _reference_problems(n: int, spec: MetricSpec, earlier: list[str]) -> Iterator[tuple[str, str]]:
    """Metrics named by ``at_metric`` and ``of`` must be measured before this one."""
    opts = spec.typed_options
    named = [("at_metric", getattr(opts, "at_metric", None))]
    named += [("of", name) for name in (opts.of or ())]
    for key, name in named:
        if name is not None and name not in earlier:
            hint = did_you_mean(name, earlier)
            hint = f"; {hint}" if hint else ""
            yield (f"metrics[{n}].options.{key}",
                   f"{name!r} is not a metric defined before {spec.name!r}{hint}")


def _metric_problems(experiment: Experiment) -> Iterator[tuple[str, str]]:
    from hilqual.rig.params import RIG_SCHEMA

    names = [m.name for m in experiment.metrics]
    known = trace_columns(experiment)
    rig_keys = [f"{section}.{key}" for section, keys in RIG_SCHEMA.items() for key in keys]
    for n, spec in enumerate(experiment.metrics):
        if names.count(spec.name) > 1:
            yield f"metrics[{n}].name", f"metric {spec.name!r} defined twice"
        if spec.window is not None and spec.window[1] > experiment.duration:
            yield f"metrics[{n}].window", (f"window ends at {spec.window[1]:g} s, after the "
                                           f"duration {experiment.duration:g} s")
        for column in spec.columns():
            if column not in known:
                where = "input" if column == spec.input else "output" if column == spec.output else "options"
                yield f"metrics[{n}].{where}", _column_problem(column, known)
        yield from _reference_problems(n, spec, names[:n])
        if spec.kind == "rig_parameter":
            opts = spec.typed_options
            for key in (*opts.keys, opts.minus_parameter):
                if key is not None and key not in rig_keys:
                    hint = did_you_mean(key, rig_keys)
                    hint = f"; {hint}" if hint else ""
                    yield f"metrics[{n}].options", f"no rig parameter {key!r}{hint}"
    own = [c.name for c in experiment.criteria if c.is_user]
    for n, criterion in enumerate(experiment.criteria):
        if criterion.metric not in names:
            yield f"criteria[{n}].metric", (f"metric {criterion.metric!r} is not defined in "
                                            f"[[metrics]] (defined: {names})")
        if criterion.is_user:
            if own.count(criterion.name) > 1:
                yield f"criteria[{n}].name", f"criterion name {criterion.name!r} used twice"
            continue
        if criterion.figure not in experiment.figures:
            yield f"criteria[{n}].figure", (f"figure {criterion.figure!r} is not in this "
                                            f"experiment's figures {list(experiment.figures)}")
