"""An experiment spec as the rig's stimulus: a :class:`hilqual.rig.Scenario`.

The references, valve command and switches of the catalogue's signal specs are sampled at the
rig's controller step; the environment is built on the rig (its displacement and nominal
speed convert the thesis's per-normalized-speed units).  What a rig adapter runs (the twin, an
FMU) and what ``hilqual stimuli export`` writes for a real rig.
"""

from __future__ import annotations

import numpy as np

from hilqual.catalogue.schema import Experiment
from hilqual.rig.simulate import PortSetup, Scenario

__all__ = ["build_scenario"]


def _samples(spec, n: int, dt: float) -> np.ndarray:
    return np.asarray(spec.sample(np.arange(n) * dt), dtype=float)


def _port(experiment: Experiment, name: str, n: int, dt: float) -> PortSetup:
    port = getattr(experiment.ports, name)
    if port.mode == "environment":
        return PortSetup("environment")
    reference = _samples(port.reference, n, dt)
    initial = float(reference[0]) if port.mode == "pressure" else 0.0
    return PortSetup(port.mode, reference, initial_pressure=initial)


def build_scenario(experiment: Experiment, rig) -> Scenario:
    """The rig Scenario an experiment spec describes (references sampled per 1 ms step)."""
    dt = rig["timing.controller_step"]
    n = int(round(experiment.duration / dt))
    setup = experiment.setup
    pulse = setup.pulse_compensation
    pulse = bool(pulse) if isinstance(pulse, bool) else _samples(pulse, n, dt)
    environment = None
    if experiment.environment is not None:
        from hilqual.environments.dispatch import make_environment_on_rig

        environment = make_environment_on_rig(experiment.environment.kind,
                                              experiment.environment.parameters, rig,
                                              file=experiment.source)
    bench = {}
    if experiment.bench is not None:  # the circuit of thesis Fig. 12 on that port
        port = experiment.bench.port
        bench = {f"bench_flow_{port}": experiment.bench.flow,
                 f"bench_supply_pressure_{port}": experiment.bench.supply_pressure}
    return Scenario(
        experiment.duration, port_a=_port(experiment, "a", n, dt),
        port_b=_port(experiment, "b", n, dt),
        valve_command=_samples(experiment.valve.command, n, dt),
        pressure_design=setup.pressure_controller, pulse_compensation=pulse,
        supply=setup.supply, supply_flow=setup.supply_flow, environment=environment,
        initial_temperature_c=setup.oil_temperature, **bench)
