"""Kind ids, the engine's one entry point, and the registry of environments by name.

The rig engine keeps ``kind`` (an int), ``params``, ``state`` and an ``out`` buffer of length
:data:`MAX_SIGNALS` and calls :func:`environment_step` once per 1 ms controller step, before
the controllers (docs/CONTRACTS.md).

====  ====================================  =========================  ==================
kind  name                                  class                      port modes (A, B)
====  ====================================  =========================  ==================
 0    none                                  —  (``out`` untouched)     —
 1    infinite_cylinder_flow_to_pressure    InfiniteCylinderFlowTo…    pressure, speed
 2    infinite_cylinder_pressure_to_flow    InfiniteCylinderPressur…   speed, speed
 3    backhoe_boom                          BackhoeBoom                speed, speed
====  ====================================  =========================  ==================
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numba

from hilqual.environments.backhoe import BackhoeBoom, backhoe_boom_step
from hilqual.environments.base import Environment
from hilqual.environments.cylinder import (
    InfiniteCylinderFlowToPressure,
    InfiniteCylinderPressureToFlow,
    flow_to_pressure_step,
    pressure_to_flow_step,
)
from hilqual.errors import InputError

__all__ = [
    "KIND_NONE",
    "KIND_CYLINDER_FLOW_TO_PRESSURE",
    "KIND_CYLINDER_PRESSURE_TO_FLOW",
    "KIND_BACKHOE_BOOM",
    "ENVIRONMENTS",
    "MAX_SIGNALS",
    "environment_step",
    "make_environment",
    "make_environment_on_rig",
]

KIND_NONE = 0
KIND_CYLINDER_FLOW_TO_PRESSURE = InfiniteCylinderFlowToPressure.kind  # 1
KIND_CYLINDER_PRESSURE_TO_FLOW = InfiniteCylinderPressureToFlow.kind  # 2
KIND_BACKHOE_BOOM = BackhoeBoom.kind  # 3

ENVIRONMENTS: dict[str, type[Environment]] = {
    cls.name: cls
    for cls in (InfiniteCylinderFlowToPressure, InfiniteCylinderPressureToFlow, BackhoeBoom)
}

#: Largest ``out`` length of any environment (2 port references + internal signals).
MAX_SIGNALS = max(2 + len(cls.signal_names) for cls in ENVIRONMENTS.values())


@numba.njit(cache=True)
def environment_step(kind, params, state, measured, out, dt):
    """Step the environment of ``kind`` once (see the table in the module docstring).

    Parameters
    ----------
    kind : int
        Kind id; 0 does nothing.
    params, state : float64[:]
        From ``Environment.params_array()`` / ``initial_state()``; ``state`` is updated.
    measured : float64[:]
        ``[p_a_pa, p_b_pa, omega_a_rad_s, omega_b_rad_s, valve_cmd_v]``.
    out : float64[:]
        At least ``Environment.out_length`` long (``MAX_SIGNALS`` always is); entries past
        it are left untouched.
    dt : float
        Controller step [s].
    """
    if kind == 1:
        flow_to_pressure_step(params, state, measured, out, dt)
    elif kind == 2:
        pressure_to_flow_step(params, state, measured, out, dt)
    elif kind == 3:
        backhoe_boom_step(params, state, measured, out, dt)
    elif kind != 0:
        raise ValueError("unknown environment kind")


def make_environment(kind_name: str, config: Mapping[str, Any] | None = None, *,
                     displacement_m3_rad: float, nominal_speed_rad_s: float,
                     file: str | Path | None = None) -> Environment:
    """Build an environment by name from its defaults file and ``config`` overrides.

    ``kind_name`` is a key of :data:`ENVIRONMENTS`; the other parameters and the errors are
    those of :meth:`Environment.from_config` (an unknown name is an InputError too).
    """
    if kind_name not in ENVIRONMENTS:
        raise InputError(f"unknown environment {kind_name!r}; known: "
                         + ", ".join(sorted(ENVIRONMENTS)), file=file, key="environment")
    return ENVIRONMENTS[kind_name].from_config(config, displacement_m3_rad=displacement_m3_rad,
                                               nominal_speed_rad_s=nominal_speed_rad_s, file=file)


def make_environment_on_rig(kind_name: str, config: Mapping[str, Any] | None, rig, *,
                            file: str | Path | None = None) -> Environment:
    """:func:`make_environment` with the displacement and nominal speed of ``rig``."""
    return make_environment(kind_name, config, displacement_m3_rad=rig["gear_motor.displacement"],
                            nominal_speed_rad_s=rig["motor.nominal_speed"], file=file)
