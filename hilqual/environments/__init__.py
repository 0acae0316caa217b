"""Emulated environments (thesis ch. V): the infinite cylinder in both causalities and the
backhoe boom.

Pure ``@numba.njit`` step functions ``step(params, state, measured, out, dt)``
(docs/CONTRACTS.md) do the physics; small :class:`Environment` classes gather validated
parameters from ``reference_data/environments/*.toml`` and catalogue overrides; the engine
calls :func:`environment_step` with the environment's ``kind``.

Building one::

    env = make_environment("backhoe_boom", {"inertia": "250 kg*m^2"},
                           displacement_m3_rad=1.513e-6, nominal_speed_rad_s=314.159)
    params, state = env.params_array(), env.initial_state()
    out = np.zeros(MAX_SIGNALS)
    environment_step(env.kind, params, state, measured, out, 1e-3)
"""

from hilqual._jit_cache import configure_jit_cache

configure_jit_cache()  # before any compiled step function is defined

from hilqual.environments.backhoe import BackhoeBoom  # noqa: E402
from hilqual.environments.base import Environment, PortModes  # noqa: E402
from hilqual.environments.cylinder import (  # noqa: E402
    InfiniteCylinderFlowToPressure,
    InfiniteCylinderPressureToFlow,
)
from hilqual.environments.dispatch import (  # noqa: E402
    ENVIRONMENTS,
    KIND_BACKHOE_BOOM,
    KIND_CYLINDER_FLOW_TO_PRESSURE,
    KIND_CYLINDER_PRESSURE_TO_FLOW,
    KIND_NONE,
    MAX_SIGNALS,
    environment_step,
    make_environment,
)

__all__ = [
    # building
    "make_environment",
    "ENVIRONMENTS",
    "Environment",
    "PortModes",
    # the environments
    "InfiniteCylinderFlowToPressure",
    "InfiniteCylinderPressureToFlow",
    "BackhoeBoom",
    # the engine's entry point
    "environment_step",
    "MAX_SIGNALS",
    "KIND_NONE",
    "KIND_CYLINDER_FLOW_TO_PRESSURE",
    "KIND_CYLINDER_PRESSURE_TO_FLOW",
    "KIND_BACKHOE_BOOM",
]
