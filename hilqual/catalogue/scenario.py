"""An experiment spec as the rig's stimulus: a :class:`hilqual.rig.Scenario`.

The references, valve command and switches of the catalogue's signal specs are sampled at the
rig's controller step; the environment is built on the rig (its displacement and nominal
speed convert the thesis's per-normalized-speed units).  What a rig adapter runs (the twin, an
FMU) and what ``hilqual stimuli export`` writes for a real rig.
"""

from __future__ import annotations

import json

import numpy as np

from hilqual.catalogue.schema import Experiment
from hilqual.rig.scenario import PortSetup, Scenario

__all__ = ["build_scenario", "environment_on_rig", "environment_key", "EnvironmentMemo"]


#: the specs sampled last: id -> (spec, n, dt, samples).  A spec is frozen and its
#: samples depend on (n, dt) alone: a record and its quiet re-run, and a sweep's samples (whose
#: experiments share the nominal one's signals), sample each once.
_SAMPLED: dict[int, tuple] = {}
_SAMPLED_KEPT = 4  # the most an experiment samples: two port references, valve, pulse switch


def _samples(spec, n: int, dt: float) -> np.ndarray:
    """``spec`` on the controller grid ``k * dt`` (k < n): a new array each call."""
    hit = _SAMPLED.get(id(spec))
    if hit is None or hit[0] is not spec or hit[1] != n or hit[2] != dt:
        if len(_SAMPLED) >= _SAMPLED_KEPT:
            _SAMPLED.clear()
        hit = _SAMPLED[id(spec)] = (spec, n, dt,
                                    np.asarray(spec.sample(np.arange(n) * dt), dtype=float))
    return hit[3].copy()


def _port(experiment: Experiment, name: str, n: int, dt: float) -> PortSetup:
    port = getattr(experiment.ports, name)
    if port.mode == "environment":
        return PortSetup("environment")
    reference = _samples(port.reference, n, dt)
    initial = float(reference[0]) if port.mode == "pressure" else 0.0
    return PortSetup(port.mode, reference, initial_pressure=initial)


def build_scenario(experiment: Experiment, rig, *, environment=None) -> Scenario:
    """The rig Scenario an experiment spec describes (references sampled per 1 ms step).

    ``environment``: the experiment's environment already built on ``rig``
    (:func:`environment_on_rig`; default: built here).
    """
    dt = rig["timing.controller_step"]
    n = int(round(experiment.duration / dt))
    setup = experiment.setup
    pulse = setup.pulse_compensation
    pulse = bool(pulse) if isinstance(pulse, bool) else _samples(pulse, n, dt)
    if experiment.environment is None:
        environment = None
    elif environment is None:
        environment = environment_on_rig(experiment, rig)
    bench = {}
    if experiment.bench is not None:  # the circuit of thesis Fig. 12 on that port
        port = experiment.bench.port
        bench = {f"bench_flow_{port}": experiment.bench.flow,
                 f"bench_supply_pressure_{port}": experiment.bench.supply_pressure,
                 f"bench_regulated_{port}": experiment.bench.regulated}
    return Scenario(
        experiment.duration, port_a=_port(experiment, "a", n, dt),
        port_b=_port(experiment, "b", n, dt),
        valve_command=_samples(experiment.valve.command, n, dt),
        pressure_design=setup.pressure_controller, pulse_compensation=pulse,
        supply=setup.supply, supply_flow=setup.supply_flow, environment=environment,
        initial_temperature_c=setup.oil_temperature, **bench)


def environment_on_rig(experiment: Experiment, rig):
    """The experiment's environment (None without one) built on ``rig``: what it depends on is
    :func:`environment_key`."""
    if experiment.environment is None:
        return None
    from hilqual.environments.dispatch import make_environment_on_rig

    return make_environment_on_rig(experiment.environment.kind, experiment.environment.parameters,
                                   rig, file=experiment.source)


def environment_key(experiment: Experiment, rig) -> tuple:
    """What :func:`environment_on_rig` reads: the environment's kind and parameters and the
    rig's displacement and nominal speed (the units per normalized speed); equal keys give
    equal environments."""
    spec = experiment.environment
    parameters = None if spec is None else json.dumps(spec.parameters, sort_keys=True, default=repr)
    return (None if spec is None else spec.kind, parameters, str(experiment.source),
            rig["gear_motor.displacement"], rig["motor.nominal_speed"])


class EnvironmentMemo:
    """Environments on rigs, each built once per :func:`environment_key` (a frozen value):
    ``memo(experiment, rig)`` is :func:`environment_on_rig`'s result.  At most ``kept`` are
    held (a sweep over the displacement builds one per sample)."""

    def __init__(self, kept: int = 64) -> None:
        self._built: dict[tuple, object] = {}
        self._kept = kept

    def __call__(self, experiment: Experiment, rig):
        key = environment_key(experiment, rig)
        if key not in self._built:
            if len(self._built) >= self._kept:
                self._built.clear()
            self._built[key] = environment_on_rig(experiment, rig)
        return self._built[key]
