"""H1's quiet re-run: an experiment run again on a rig with its sensor noise, quantisation and
gear ripple off (the record rig's own controller tables), and its limit-cycle check joined to
each seed's record.

A quiet re-run does not depend on the seed, so the suite makes one per experiment and sweep
point (a task of its own, :func:`hilqual.suite.runner.plan_tasks` with ``quiet``) and
:func:`attach_quiet` completes each seed's record health with it; a caller running several
seeds itself passes one :class:`QuietRun` to each (``run_experiment(..., quiet=run)``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Sequence

from hilqual.catalogue.scenario import build_scenario
from hilqual.catalogue.schema import Experiment
from hilqual.errors import failure_text
from hilqual.metrics.health import HealthMetrics, HealthProblem, with_quiet
from hilqual.qualify.health import quiet_health

__all__ = ["QuietRun", "quiet_run", "attach_quiet", "adapter_of"]


@dataclass(frozen=True)
class QuietRun:
    """The quiet re-run of an experiment on a rig (:func:`quiet_run`): its trace (None when it
    could not be made) and H1's limit-cycle check on it."""

    trace: Any
    health: HealthMetrics


def adapter_of(rig, tables=None):
    """``rig`` as a rig adapter: an adapter as it is, a RigParameters on the twin with
    ``tables``."""
    from hilqual.adapters import TwinAdapter

    return rig if hasattr(rig, "kind") else TwinAdapter(rig, tables)


def quiet_run(experiment: Experiment, rig, *, tables=None, name: str | None = None,
              environment=None, seed: int | None = None) -> QuietRun | None:
    """The quiet re-run of ``experiment`` (noise, quantisation and gear ripple off, the rig's
    own controller tables) and H1's limit-cycle check on it; None when the rig cannot run
    quiet (:meth:`hilqual.adapters.RigAdapter.quiet`).

    A re-run that fails (diverges, or the rig raises) is a ``quiet`` health problem saying
    why: the limit cycles of the record cannot be judged.  ``seed``: the noise seed (default
    the experiment's own; a quiet run draws nothing from it).
    """
    adapter = adapter_of(rig, tables)
    if not getattr(adapter, "runs_quiet", False):
        return None
    try:
        quiet = adapter.quiet()
        scenario = build_scenario(experiment, quiet.parameters, environment=environment)
        trace = quiet.run(name or experiment.id, scenario,
                          int(experiment.seed) if seed is None else seed)
    except Exception as exc:  # noqa: BLE001 - reported as H1's problem, the record stands
        problem = HealthProblem("quiet", "quiet re-run", f"could not be made: "
                                f"{failure_text(exc)}", 0.0, float(experiment.duration))
        return QuietRun(None, HealthMetrics(False, (problem,)))
    return QuietRun(trace, quiet_health(experiment, trace))


def attach_quiet(results: Sequence[Any]) -> list[Any]:
    """Each seed's result whose record waits for its point's quiet re-run (``quiet_apart``),
    its health completed with that run's limit-cycle check
    (:func:`hilqual.metrics.health.with_quiet`); the quiet results themselves left out.

    A seed's result without its quiet re-run (the quiet task did not end) fails H1 with a
    ``quiet`` problem: its limit cycles cannot be judged.
    """
    quiet = {(r.experiment_id, r.point): r for r in results if r.quiet}
    out = []
    for r in results:
        if r.quiet:
            continue
        if r.quiet_apart and r.health is not None:
            q = quiet.get((r.experiment_id, r.point))
            if q is not None and q.health is not None:
                r = replace(r, health=with_quiet(r.health, q.health))
            else:
                why = (q.error if q is not None and q.error else "it did not run")
                problem = HealthProblem("quiet", "quiet re-run", f"could not be made: {why}",
                                        0.0, 0.0)
                r = replace(r, health=with_quiet(r.health, HealthMetrics(False, (problem,))))
        out.append(r)
    return out
