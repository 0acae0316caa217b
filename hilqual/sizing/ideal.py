"""What the real cylinder would see: the valve feeding the environment through an ideal actuator.

Ch. VI sizes a motor pair from the environment's q_max, p_max and q̇_max.  They are taken
here from a run without the motor pair: the rig's PVG 32 valve (its physics and the values
of the rig file) feeds two oil volumes -- the rod (A) and cap (B) chambers -- whose
pressures drive the environment's mechanics (:mod:`hilqual.environments`), and the
environment's motion takes oil out of them as an ideal actuator would: exactly the flow its
speed references ask for, ``q = k_d·ω_ref`` = ``−A_rod·ẋ`` (rod), ``+A_cap·ẋ`` (cap)
(docs/CONTRACTS.md), with no inertia, delay, leakage or torque limit.

Per 1 ms step (the rig's controller step, thesis p. 57), as the rig engine does:

1. the environment's step takes the two chamber pressures and integrates its mechanics
   (pressure-to-flow causality; a flow-to-pressure cylinder is the same physical cylinder,
   so it runs as its pressure-to-flow twin: :func:`physical_environment`);
2. the actuator flows of its speed references are held over the step;
3. the chambers and the valve are integrated over the rig's plant sub-steps:

   - chamber: ``(V/β_eff(p))·ṗ = q_valve − q_actuator − q_relief`` with the rig's hose
     volume V and the entrained-air bulk modulus of :func:`hilqual.rig.physics.
     effective_bulk_modulus` (linearly implicit Euler, floored at vapour pressure, as the
     rig's hose nodes); the rig's hoses "become part of the hardware" (thesis p. 94), so an
     ideal actuator at their end is what the valve would drive;
   - valve: the PVES spool (lag + rate limit), the pressure-compensated meter-in edge and
     the meter-out orifice with the line loss -- the rig's own functions
     (``hilqual.rig.plant._port_flow`` and ``_compensator_rate``, built on
     :func:`~hilqual.rig.physics.spool_opening` and
     :func:`~hilqual.rig.physics.series_restriction_flow`) on the rig's parameters -- and the
     work-port shock valves;
   - supply: a load-sensing source, quasi-static: it delivers up to the experiment's supply
     flow (6 GPM, thesis p. 59) at up to the rig's source pressure; the P gallery stands at
     the load-sensing pressure + standby + the bypassed flow over the bypass gain (the rig's
     open-centre inlet without its hose dynamics).

The oil temperature is held at the experiment's initial temperature (viscosity of the line
loss).  Deterministic: no noise, same inputs → same numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import pandas as pd
from numba import njit

from hilqual.environments import (
    ENVIRONMENTS,
    MAX_SIGNALS,
    Environment,
    InfiniteCylinderFlowToPressure,
    InfiniteCylinderPressureToFlow,
    environment_step,
    make_environment,
)
from hilqual.errors import InputError, SimulationError
from hilqual.rig.physics import effective_bulk_modulus, smooth_positive, spool_opening, viscosity_ratio
from hilqual.rig.plant import RELIEF_WIDTH_PA, PlantParams, _compensator_rate, _port_flow, plant_params
from hilqual.sizing.equations import shaft_torque_history_nm

__all__ = [
    "IDEAL_COLUMNS",
    "physical_environment",
    "simulate_ideal",
    "Peak",
    "Requirements",
    "requirements_of",
    "flow_rates_m3_s2",
    "peak_shaft_torque_nm",
]

#: Columns of :func:`simulate_ideal`'s trace (then the environment's signals, ``env_``).
IDEAL_COLUMNS = (
    "time_s", "valve_cmd_v", "spool_pos",
    "pressure_a_pa", "pressure_b_pa",                     # chambers (rod, cap)
    "flow_a_m3_s", "flow_b_m3_s",                         # valve → chamber
    "flow_actuator_a_m3_s", "flow_actuator_b_m3_s",       # chamber → ideal actuator, k_d·ω_ref
    "flow_relief_a_m3_s", "flow_relief_b_m3_s",           # chamber → tank, shock valves
)
_N_REC = len(IDEAL_COLUMNS) - 1  # recorded per step (time added afterwards)

#: Keys only the flow-to-pressure cylinder has (its differentiator and filter).
_CAUSALITY_KEYS = frozenset(InfiniteCylinderFlowToPressure.schema.model_fields) - frozenset(
    InfiniteCylinderPressureToFlow.schema.model_fields)


def physical_environment(kind_name: str, config: Mapping[str, Any] | None, rig, *,
                         file=None) -> Environment:
    """The environment as a physical load: built on ``rig``, in pressure-to-flow causality.

    A ``infinite_cylinder_flow_to_pressure`` entry becomes an
    ``infinite_cylinder_pressure_to_flow`` of the same mass, areas and friction (its
    differentiator and filter keys dropped): with an ideal actuator the causality of the
    emulation does not exist, only the cylinder.

    Raises
    ------
    InputError
        Unknown environment or bad parameter (names ``file`` and the key).
    """
    config = dict(config or {})
    if kind_name == InfiniteCylinderFlowToPressure.name:
        kind_name = InfiniteCylinderPressureToFlow.name
        config = {k: v for k, v in config.items() if k not in _CAUSALITY_KEYS}
    if kind_name not in ENVIRONMENTS:
        raise InputError(f"unknown environment {kind_name!r}; known: "
                         + ", ".join(sorted(ENVIRONMENTS)), file=file, key="environment.kind")
    return make_environment(kind_name, config, displacement_m3_rad=rig["gear_motor.displacement"],
                            nominal_speed_rad_s=rig["motor.nominal_speed"], file=file)


@njit(cache=True)
def _relief(pressure, P):
    """Shock-valve flow out of a chamber [m³/s] and its slope [m³/(s·Pa)] (as the rig's)."""
    over = pressure - P.relief_pressure
    flow = P.relief_gain * smooth_positive(over, RELIEF_WIDTH_PA)
    slope = P.relief_gain * 0.5 * (1.0 + over / math.sqrt(over * over + RELIEF_WIDTH_PA * RELIEF_WIDTH_PA))
    return flow, slope


@njit(cache=True)
def _chamber_step(p, q_valve, slope_valve, q_actuator, P, h):
    """One linearly implicit Euler step of a chamber's pressure [Pa]; returns (p, relief flow).

    ``(V/β_eff)·ṗ = q_valve − q_actuator − q_relief`` (the rig's hose node, thesis p. 37).
    """
    q_relief, relief_slope = _relief(p, P)
    beta = effective_bulk_modulus(max(p + P.atmospheric, P.vapour_gauge + P.atmospheric),
                                  P.bulk_modulus, P.air_pressure)
    capacitance = P.hose_volume / beta
    rate = (q_valve - q_actuator - q_relief) / capacitance
    if p <= P.vapour_gauge and rate < 0.0:
        rate = 0.0  # cavitation: the floor holds
    jac = (slope_valve - relief_slope) / capacitance
    return max(p + h * rate / (1.0 - h * jac), P.vapour_gauge), q_relief


@njit(cache=True)
def _valve_step(x, q_act_a, q_act_b, command, P, mu, supply_flow, h, rec):
    """One plant sub-step of the valve and both chambers; ``x = [p_a, p_b, comp_a, comp_b,
    spool]`` updated in place; ``rec`` gets the valve and relief flows [m³/s]."""
    p_a, p_b, comp_a, comp_b, spool = x[0], x[1], x[2], x[3], x[4]
    # valve -> chambers (spool > 0: P->A, B->T; spool < 0: P->B, A->T), the rig's edges
    opening = spool_opening(spool, P.overlap, P.opening_exponent)
    q_a, s_a, in_a = _port_flow(p_a, comp_a, opening, spool > 0.0, P, mu)
    q_b, s_b, in_b = _port_flow(p_b, comp_b, opening, spool < 0.0, P, mu)
    if in_a and q_a > supply_flow:
        q_a, s_a = supply_flow, 0.0  # the supply delivers no more
    if in_b and q_b > supply_flow:
        q_b, s_b = supply_flow, 0.0
    port_a = p_a + P.line_laminar * mu * q_a + P.line_turbulent * q_a * abs(q_a)
    port_b = p_b + P.line_laminar * mu * q_b + P.line_turbulent * q_b * abs(q_b)
    p_ls, q_in = 0.0, 0.0
    if in_a:
        p_ls, q_in = port_a, q_a
    elif in_b:
        p_ls, q_in = port_b, q_b
    # load-sensing open-centre inlet: standby above the LS pressure, plus the bypassed flow
    gallery = min(p_ls + P.standby + max(supply_flow - q_in, 0.0) / P.bypass_gain, P.source_pressure)
    rate_a, _ = _compensator_rate(comp_a, port_a, gallery, in_a and q_a > 0.0, P)
    rate_b, _ = _compensator_rate(comp_b, port_b, gallery, in_b and q_b > 0.0, P)
    x[0], rec[0] = _chamber_step(p_a, q_a, s_a, q_act_a, P, h)
    x[1], rec[1] = _chamber_step(p_b, q_b, s_b, q_act_b, P, h)
    x[2] = comp_a + h * rate_a
    x[3] = comp_b + h * rate_b
    # PVES spool: first-order position loop with a rate limit (the rig's)
    target = min(1.0, max(-1.0, (P.valve_neutral - command) / P.valve_offset))
    x[4] = min(1.0, max(-1.0, spool + h * min(P.spool_rate, max(-P.spool_rate, (target - spool) / P.spool_time_constant))))
    rec[2], rec[3] = q_a, q_b


@njit(cache=True)
def _run(kind, env_params, env_state, displacement, valve_command, x, P, mu, supply_flow, dt,
         n_sub, records, signals, n_signals):
    """The loop of the module docstring; fills ``records`` [n, _N_REC] and ``signals``."""
    out = np.zeros(MAX_SIGNALS)
    measured = np.zeros(5)
    flows = np.zeros(4)
    h = dt / n_sub
    omega_a = omega_b = 0.0
    for k in range(valve_command.size):
        measured[0], measured[1] = x[0], x[1]
        measured[2], measured[3], measured[4] = omega_a, omega_b, valve_command[k]
        records[k, 0], records[k, 1], records[k, 2], records[k, 3] = valve_command[k], x[4], x[0], x[1]
        environment_step(kind, env_params, env_state, measured, out, dt)
        omega_a, omega_b = out[0], out[1]  # the ideal actuator follows its references exactly
        q_act_a, q_act_b = displacement * omega_a, displacement * omega_b
        for i in (4, 5, 8, 9):
            records[k, i] = 0.0
        for j in range(n_sub):  # valve and relief flows: means over the step's sub-steps
            _valve_step(x, q_act_a, q_act_b, valve_command[k], P, mu, supply_flow, h, flows)
            records[k, 4] += flows[2] / n_sub
            records[k, 5] += flows[3] / n_sub
            records[k, 8] += flows[0] / n_sub
            records[k, 9] += flows[1] / n_sub
        records[k, 6], records[k, 7] = q_act_a, q_act_b
        for i in range(n_signals):
            signals[k, i] = out[2 + i]
        if not (math.isfinite(x[0]) and math.isfinite(x[1])):
            return False
    return True


def simulate_ideal(environment: Environment, valve_command, rig, *,
                   supply_flow_m3_s: float | None = None,
                   oil_temperature_c: float | None = None) -> pd.DataFrame:
    """Run the valve on the environment through an ideal actuator (module docstring).

    Parameters
    ----------
    environment : Environment
        In pressure-to-flow causality (:func:`physical_environment`).
    valve_command : array
        PVG 32 command [V] per controller step of ``rig`` (6 V neutral); its length sets the
        duration.
    rig : RigParameters
        Valve, hose, oil, supply and timing values.
    supply_flow_m3_s : float, optional
        Supply flow limit [m³/s]; default the rig's ``supply.flow_reference``.
    oil_temperature_c : float, optional
        Oil temperature [°C] for the line-loss viscosity; default the rig's initial one.

    Returns
    -------
    pandas.DataFrame
        :data:`IDEAL_COLUMNS` (SI) at the controller step: command, spool and pressures at
        the start of each step, the valve and relief flows their means over its sub-steps,
        the actuator flows those the environment asks for over it; then the environment's
        signals as ``env_<name>``.

    Raises
    ------
    SimulationError
        When a pressure becomes non-finite.
    """
    if environment.port_modes != ("speed", "speed"):
        raise InputError(f"{environment.name} gives pressure references; build the environment "
                         "with physical_environment()", key="environment.kind")
    P: PlantParams = plant_params(rig)
    dt = rig["timing.controller_step"]
    n_sub = int(round(dt / rig["timing.plant_substep"]))
    command = np.ascontiguousarray(valve_command, dtype=float)
    supply = rig["supply.flow_reference"] if supply_flow_m3_s is None else supply_flow_m3_s
    temperature = rig["thermal.initial_temperature"] if oil_temperature_c is None else oil_temperature_c
    mu = viscosity_ratio(temperature, P.reference_temperature, P.viscosity_coefficient)
    p_a, p_b = environment.initial_port_pressures()
    standby = P.standby + supply / P.bypass_gain  # closed edges: the compensators stand open
    x = np.array([p_a, p_b, standby, standby, 0.0])
    n, names = command.size, environment.signal_names
    records, signals = np.zeros((n, _N_REC)), np.zeros((n, len(names)))
    finite = _run(environment.kind, environment.params_array(), environment.initial_state(),
                  environment.displacement_m3_rad, command, x, P, mu, float(supply), dt, n_sub,
                  records, signals, len(names))
    if not finite:
        raise SimulationError("the ideal-actuator run diverged (non-finite chamber pressure)")
    frame = pd.DataFrame(records, columns=IDEAL_COLUMNS[1:])
    frame.insert(0, "time_s", np.arange(n) * dt)
    for i, name in enumerate(names):
        frame[f"env_{name}"] = signals[:, i]
    return frame


@dataclass(frozen=True)
class Peak:
    """The largest magnitude of a signal over both ports: value, port ('a'/'b') and time."""

    value: float
    port: str
    time_s: float


@dataclass(frozen=True)
class Requirements:
    """Ch. VI's defining parameters of an environment, from an ideal-actuator trace.

    Attributes
    ----------
    flow_max : Peak  q_max [m³/s], largest |actuator flow|
    pressure_max : Peak  p_max [Pa], largest chamber pressure
    flow_rate_max : Peak  q̇_max [m³/s²], largest |d(actuator flow)/dt|
    """

    flow_max: Peak
    pressure_max: Peak
    flow_rate_max: Peak


def _windowed(trace: pd.DataFrame, window: tuple[float, float] | None) -> pd.DataFrame:
    if window is None:
        return trace
    trace = trace[(trace["time_s"] >= window[0]) & (trace["time_s"] <= window[1])]
    if len(trace) < 2:
        raise InputError(f"window {list(window)} s holds fewer than two samples", key="--window")
    return trace


def flow_rates_m3_s2(trace: pd.DataFrame) -> dict[str, np.ndarray]:
    """d(actuator flow)/dt per port [m³/s²]: the backward difference over one step (0 at the
    first sample); for the pressure-to-flow cylinder the exact mean of A·ẍ over the step."""
    dt = float(trace["time_s"].iloc[1] - trace["time_s"].iloc[0])
    return {port: np.diff(trace[f"flow_actuator_{port}_m3_s"].to_numpy(), prepend=np.nan) / dt
            for port in "ab"}


def requirements_of(trace: pd.DataFrame, window: tuple[float, float] | None = None) -> Requirements:
    """q_max, p_max and q̇_max of an ideal-actuator trace (:func:`simulate_ideal`).

    q_max and q̇_max are the largest magnitudes over both ports (:func:`flow_rates_m3_s2`);
    p_max is the largest gauge pressure (a negative one asks for no holding torque of
    that size).

    Parameters
    ----------
    trace : DataFrame  of :func:`simulate_ideal`
    window : (start, stop), optional  time window [s]; default the whole trace
    """
    rates = {port: np.nan_to_num(rate, nan=0.0) for port, rate in flow_rates_m3_s2(trace).items()}
    trace = _windowed(trace, window)
    rates = {port: rate[trace.index.to_numpy()] for port, rate in rates.items()}
    time = trace["time_s"].to_numpy()

    def peak(values: dict, signed: bool = False) -> Peak:
        best = None
        for port in "ab":
            series = values[port] if signed else np.abs(values[port])
            k = int(np.argmax(series))
            if best is None or series[k] > best.value:
                best = Peak(float(series[k]), port, float(time[k]))
        return best

    flows = {p: trace[f"flow_actuator_{p}_m3_s"].to_numpy() for p in "ab"}
    pressures = {p: trace[f"pressure_{p}_pa"].to_numpy() for p in "ab"}
    return Requirements(flow_max=peak(flows), pressure_max=peak(pressures, signed=True),
                        flow_rate_max=peak(rates))


def peak_shaft_torque_nm(trace: pd.DataFrame, inertia_kg_m2: float,
                         viscous_friction_n_m_s_rad: float, displacement_m3_rad: float,
                         window: tuple[float, float] | None = None) -> Peak:
    """Largest |torque| an ideal unit of this J, b, k_d needs along the trace [N·m].

    :func:`hilqual.sizing.equations.shaft_torque_history_nm` on each port's pressure, flow
    and flow rate: what the trace asks at once, where ch. VI's sum assumes the three maxima
    coincide.  Parameters [kg·m²], [N·m·s/rad], [m³/rad]; ``window`` [s] as
    :func:`requirements_of`.
    """
    rates = {port: np.nan_to_num(rate, nan=0.0) for port, rate in flow_rates_m3_s2(trace).items()}
    trace = _windowed(trace, window)
    time = trace["time_s"].to_numpy()
    best = None
    for port in "ab":
        torque = np.abs(shaft_torque_history_nm(
            trace[f"pressure_{port}_pa"].to_numpy(), trace[f"flow_actuator_{port}_m3_s"].to_numpy(),
            rates[port][trace.index.to_numpy()], inertia_kg_m2, viscous_friction_n_m_s_rad,
            displacement_m3_rad))
        k = int(np.argmax(torque))
        if best is None or torque[k] > best.value:
            best = Peak(float(torque[k]), port, float(time[k]))
    return best
