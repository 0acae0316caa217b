"""What an emulated environment asks of the rig: the linear figures behind its behaviour.

Closed-form estimates (SI inside; docs/ENVIRONMENTS.md derives them) that tell before a run
whether the rig can emulate an environment, and after a run why it could or could not:

- :func:`unit_inertia_kg_m2` J_u — servo rotor + coupling + gear motor of one unit;
- :func:`hose_capacitance_m3_pa` C_h = V/β — one hose at the rig file's bulk modulus;
- :func:`motor_hose_frequency_hz` — the unit's shaft on its own hose, k_d/√(J_u·C_h)/2π,
  the resonance that bounds the rig's pressure loops (P4, Z1);
- :func:`emulation_figures` — per environment:

  ``reflected_inertia_kg_m2``
      the emulated mass (cylinder) or boom (backhoe, on the cap motor) seen on a motor's
      shaft: M·(k_d/A)² or J·(k_d/(A_cap·r))²;
  ``loop_gain_ratio`` (flow-to-pressure)
      J_M/J_u with J_M on the rod motor: the gain of the loop through which the pressure
      controller's torque ≈ k_d·p_d feeds the shaft's own acceleration back; it runs away
      once this is no longer small (thesis Figs. 44-45, C1-C2);
  ``oil_column_frequency_hz`` (pressure-to-flow, backhoe)
      the emulated mass or boom on the oil of the two rig hoses,
      √(β(A_rod² + A_cap²)/V / M)/2π or √(r²β(A_rod² + A_cap²)/V / J)/2π: the mode the
      speed loops must follow (−90° at ≈12 Hz on the thesis rig, S1).

These ignore the speed and pressure loops, friction and leakage; the suite measures what the
rig then does.
"""

from __future__ import annotations

import math

from hilqual.environments.backhoe import BackhoeBoom, moment_arm
from hilqual.environments.base import Environment
from hilqual.environments.cylinder import (
    InfiniteCylinderFlowToPressure,
    InfiniteCylinderPressureToFlow,
)

__all__ = [
    "EMULATION_QUANTITIES",
    "emulation_figures",
    "hose_capacitance_m3_pa",
    "motor_hose_frequency_hz",
    "unit_inertia_kg_m2",
]

#: Names :func:`emulation_figures` may return (also the ``quantity`` of an ``emulation`` metric).
EMULATION_QUANTITIES = ("reflected_inertia_kg_m2", "loop_gain_ratio", "oil_column_frequency_hz",
                        "motor_hose_frequency_hz", "moment_arm_m")


def unit_inertia_kg_m2(rig) -> float:
    """Inertia of one motor unit on its shaft: rotor + coupling + gear motor [kg·m²]
    (thesis appendix p. 101, R1-R2)."""
    return rig["motor.rotor_inertia"] + rig["motor.coupling_inertia"] + rig["gear_motor.inertia"]


def hose_capacitance_m3_pa(rig) -> float:
    """Hydraulic capacitance of one hose, V/β [m³/Pa] (oil above the air-release pressure)."""
    return rig["hose.volume"] / rig["hose.bulk_modulus"]


def motor_hose_frequency_hz(rig) -> float:
    """Natural frequency of a unit's shaft on its own closed hose, k_d/√(J_u·C_h)/2π [Hz]."""
    k_d = rig["gear_motor.displacement"]
    return k_d / math.sqrt(unit_inertia_kg_m2(rig) * hose_capacitance_m3_pa(rig)) / (2 * math.pi)


def _oil_stiffness_n_m(rig, area_rod: float, area_cap: float) -> float:
    """Both chambers on rig hoses, β(A_rod² + A_cap²)/V [N/m]."""
    return (area_rod**2 + area_cap**2) / hose_capacitance_m3_pa(rig)


def emulation_figures(environment: Environment, rig, *, moment_arm_m: float | None = None
                      ) -> dict[str, float]:
    """The figures of the module docstring for ``environment`` on ``rig``.

    Parameters
    ----------
    environment : Environment
        A built environment (:func:`hilqual.environments.make_environment`).
    rig : RigParameters
        The rig (SI values by dotted key).
    moment_arm_m : float, optional
        Backhoe only: the moment arm r [m] to evaluate at (e.g. read off a trace at the
        instant of interest); default the arm at the environment's initial angle.

    Returns
    -------
    dict
        ``motor_hose_frequency_hz`` always; the others as the environment has them.
    """
    k_d = rig["gear_motor.displacement"]
    out = {"motor_hose_frequency_hz": motor_hose_frequency_hz(rig)}
    if isinstance(environment, (InfiniteCylinderFlowToPressure, InfiniteCylinderPressureToFlow)):
        v = environment.values
        mass, area_rod = v["mass"], environment.area_rod_m2
        out["reflected_inertia_kg_m2"] = environment.reflected_inertia_kg_m2
        if isinstance(environment, InfiniteCylinderFlowToPressure):
            out["loop_gain_ratio"] = environment.reflected_inertia_kg_m2 / unit_inertia_kg_m2(rig)
        else:
            stiffness = _oil_stiffness_n_m(rig, area_rod, v["area_cap"])
            out["oil_column_frequency_hz"] = math.sqrt(stiffness / mass) / (2 * math.pi)
    elif isinstance(environment, BackhoeBoom):
        v = environment.values
        if moment_arm_m is None:
            moment_arm_m = moment_arm(v["initial_angle"], v["base_mount_x"], v["base_mount_y"],
                                      v["rod_eye_along"], v["rod_eye_normal"])
        area_cap, area_rod = v["area_cap"], environment.area_rod_m2
        out["moment_arm_m"] = moment_arm_m
        out["reflected_inertia_kg_m2"] = v["inertia"] * (k_d / (area_cap * moment_arm_m)) ** 2
        stiffness = moment_arm_m**2 * _oil_stiffness_n_m(rig, area_rod, area_cap)
        out["oil_column_frequency_hz"] = math.sqrt(stiffness / v["inertia"]) / (2 * math.pi)
    return out
