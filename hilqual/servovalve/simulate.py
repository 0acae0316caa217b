"""The servo-valve rig's Python API: a :class:`hilqual.rig.Scenario` in, a 1 kHz trace out.

>>> from hilqual.servovalve import load_servo_rig, simulate
>>> from hilqual.rig import Scenario, PortSetup
>>> rig = load_servo_rig("servo-valve-ramden")
>>> trace = simulate(rig, Scenario(2.0, port_a=PortSetup("pressure", 2.0e6)), seed=0)

The scenario is the one every rig gets (:func:`hilqual.catalogue.scenario.build_scenario`):
a ``pressure`` port is pressure-controlled [Pa]; a ``speed`` port is flow-controlled, its
reference [rad/s] read as the flow ``k_d w`` [m^3/s] a motor of the bench's displacement
would absorb; ``off`` closes the port's valves; an ``environment`` port takes its mode and
reference from the environment.  The motor rig's pressure-controller designs (P1-P3) and
gear-tooth pulse compensation have no counterpart here (this rig has its one pressure
controller and no gear teeth); open-loop ``torque`` and calibration-bench sources are input
errors.  A supply valve that stays saturated longer than ``servo_supply.starved_time``
makes the run :class:`NotEmulated` (an error naming why, no trace).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from hilqual.errors import InputError, SimulationError
from hilqual.rig.physics import viscosity_ratio
from hilqual.rig.plant import plant_params
from hilqual.rig.sensors import pressure_noise
from hilqual.rig.scenario import trace_frame
from hilqual.series import per_step
from hilqual.servovalve.controllers import MODE_FLOW, MODE_OFF, MODE_PRESSURE, ServoControl
from hilqual.servovalve.engine import MAX_SIGNALS, TRACE_COLUMNS, run_compiled
from hilqual.servovalve.plant import COMP_A, COMP_B, NX, P_A, P_B, P_GAL, RC_A, RC_B, ServoParams

__all__ = ["simulate", "NotEmulated", "servo_params", "bench_params", "control_params",
           "MODES", "PORT_NAMES"]

MODES = {"off": MODE_OFF, "pressure": MODE_PRESSURE, "speed": MODE_FLOW}
PORT_NAMES = ("A (rod side)", "B (cap side)")
#: key of the meter-noise stream in the run's seed sequence (the transducers use the seed)
_METER_NOISE_STREAM = 1


class NotEmulated(SimulationError):
    """The rig cannot emulate the experiment: a port needed flow its supply cannot give."""


def _oil_ratio(rig, temperature_c: float | None) -> float:
    """Viscosity ratio at the run's oil temperature (this rig has no thermal model)."""
    bench = rig.bench
    t = bench["thermal.initial_temperature"] if temperature_c is None else temperature_c
    return viscosity_ratio(t, bench["oil.reference_temperature"],
                           bench["oil.viscosity_temperature_coefficient"])


def _meter_coefficient(rig) -> float:
    """k of the meter orifice: nominal flow / sqrt(nominal drop) [m^3/(s*Pa^0.5)]."""
    return rig["flow_meter.nominal_flow"] / math.sqrt(rig["flow_meter.nominal_pressure_drop"])


def _flow_gain(rig) -> float:
    return rig["servo_valve.rated_flow"] / math.sqrt(rig["servo_valve.rated_pressure_drop"])


def _inverse_lag(rig) -> float:
    """Lag of the valve inverse [s]: the servo spool (``2 zeta / w_n``), the transducers'
    RC read-out and one controller step."""
    spool = 2.0 * rig["servo_valve.damping"] / (2.0 * math.pi * rig["servo_valve.natural_frequency"])
    return spool + 1.0 / (2.0 * math.pi * rig["sensors.rc_cutoff"]) + rig["timing.controller_step"]


def _supply_pressure(rig) -> float:
    """The supply valves' feed: the extra supply, or without it the charge supply [Pa]."""
    return rig["servo_supply.extra_pressure" if rig.extra_supply else "servo_supply.charge_pressure"]


def bench_params(rig):
    """The bench's compiled plant values (valve under test, hoses, oil, read-out)."""
    return plant_params(rig.bench)


def _leakage_gain(rig) -> float:
    """c_l of one land: null leakage / sqrt(its stated drop) [m^3/(s*Pa^0.5)]."""
    return rig["servo_valve.null_leakage"] / math.sqrt(rig["servo_valve.leakage_pressure_drop"])


def servo_params(rig, temperature_c: float | None = None) -> ServoParams:
    """The servo rig's plant values (SI) at the run's oil temperature."""
    return ServoParams(
        flow_gain=_flow_gain(rig), leakage_gain=_leakage_gain(rig),
        natural_frequency=2.0 * math.pi * rig["servo_valve.natural_frequency"],
        damping=rig["servo_valve.damping"], supply_pressure=_supply_pressure(rig),
        meter_coefficient=_meter_coefficient(rig),
        viscosity_ratio=_oil_ratio(rig, temperature_c))


def control_params(rig, temperature_c: float | None = None) -> ServoControl:
    """Controller constants (SI); the line loss at the run's oil temperature, the meter's
    drop with the line's turbulent term (both lie between the transducer and the valves)."""
    dt = rig["timing.controller_step"]
    line = bench_params(rig)
    return ServoControl(
        dt=dt, pressure_gain=rig["servo_controller.pressure_gain"],
        gain_schedule=_inverse_lag(rig) * rig["hose.bulk_modulus"] / (2.0 * rig["hose.volume"]),
        maximum_gain_ratio=rig["servo_controller.maximum_gain_ratio"],
        derivative_time=rig["servo_controller.derivative_time"],
        derivative_alpha=math.exp(-2.0 * math.pi * rig["servo_controller.derivative_cutoff"] * dt),
        feedforward_alpha=math.exp(-2.0 * math.pi * rig["servo_controller.feedforward_cutoff"] * dt),
        flow_gain=_flow_gain(rig),
        leakage_gain=rig["servo_controller.table_leakage"] / math.sqrt(rig["servo_valve.leakage_pressure_drop"]),
        supply_pressure=_supply_pressure(rig), minimum_drop=rig["servo_controller.minimum_valve_drop"],
        line_laminar=line.line_laminar * _oil_ratio(rig, temperature_c),
        line_turbulent=line.line_turbulent + 1.0 / _meter_coefficient(rig) ** 2,
        displacement=rig["gear_motor.displacement"])


def _mode(port, env, index: int) -> tuple[int, bool]:
    name = f"ports.{'ab'[index]}"
    if port.mode == "environment":
        if env is None:
            raise InputError("mode 'environment' needs an environment", key=f"{name}.mode")
        return MODES[env.port_modes[index]], True
    if port.mode not in MODES:
        raise InputError(f"port mode {port.mode!r} does not apply to the servo-valve rig (it "
                         "has pressure, speed -- read as a flow -- off and environment ports; "
                         "open-loop torque needs a motor)", key=f"{name}.mode")
    if port.mode != "off" and port.reference is None:
        raise InputError(f"mode {port.mode!r} needs a reference", key=f"{name}.reference")
    return MODES[port.mode], False


def _check(scenario) -> None:
    if not (isinstance(scenario.duration_s, (int, float)) and math.isfinite(scenario.duration_s)
            and scenario.duration_s > 0):
        raise InputError(f"duration must be a positive number of seconds, got "
                         f"{scenario.duration_s!r}", key="duration")
    if scenario.supply not in ("regulated", "off"):
        raise InputError(f"unknown supply mode {scenario.supply!r} (regulated or off)",
                         key="setup.supply")
    for port in "ab":
        if getattr(scenario, f"bench_flow_{port}") is not None:
            # a catalogue [bench] experiment (thesis Fig. 12): a circuit of the motor rig's
            # development, not an input error; the run is reported, the suite goes on
            raise NotEmulated(f"a bench source on port {port.upper()} (the calibration bench of "
                              "thesis Fig. 12) belongs to the motor rig; the servo-valve rig "
                              "has no such bench")


def _initial_state(rig, scenario, pump_flow: float) -> np.ndarray:
    """Ports at their initial (or the environment's holding) pressures, valves closed, the
    gallery at its neutral-valve level (the bypass carrying the pump flow)."""
    x = np.zeros(NX)
    env = scenario.environment
    held = env.initial_port_pressures() if env is not None else (0.0, 0.0)
    for index, (port, ip, irc) in enumerate(((scenario.port_a, P_A, RC_A),
                                             (scenario.port_b, P_B, RC_B))):
        default = held[index] if port.mode == "environment" else 0.0
        x[ip] = x[irc] = default if port.initial_pressure is None else port.initial_pressure
    x[P_GAL] = rig["valve.standby_pressure"] + pump_flow / rig["valve.bypass_gain"]
    x[COMP_A] = x[COMP_B] = x[P_GAL]
    return x


def _noise(rig, n: int, dt: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The port transducers' noise (the motor rig's model and stream for the seed) and the
    meters' differential-transducer noise (its own stream) [Pa], each shape (2, n)."""
    ports = np.ascontiguousarray(pressure_noise(rig.bench, n, dt, seed)[:2])
    stream = np.random.SeedSequence(seed, spawn_key=(_METER_NOISE_STREAM,))
    meters = np.random.Generator(np.random.PCG64(stream)).standard_normal((2, n))
    return ports, np.ascontiguousarray(meters * rig["flow_meter.noise"])


def _environment_arrays(env):
    if env is None:
        return 0, np.zeros(1), np.zeros(1)
    return (int(env.kind), np.asarray(env.params_array(), float),
            np.asarray(env.initial_state(), float).copy())


def simulate(rig, scenario, seed: int = 0) -> pd.DataFrame:
    """Run the servo-valve rig (a :class:`~hilqual.servovalve.params.ServoRig`) on
    ``scenario`` and return its 1 kHz trace (:data:`TRACE_COLUMNS`, then ``env_*``).

    Raises
    ------
    InputError  a scenario this rig cannot take (torque ports, bench sources, bad series)
    NotEmulated  a supply valve saturated too long (names the port, the time and why)
    SimulationError  the plant state became non-finite
    """
    _check(scenario)
    dt = rig["timing.controller_step"]
    n = int(round(scenario.duration_s / dt))
    env = scenario.environment
    (mode_a, env_a), (mode_b, env_b) = (_mode(scenario.port_a, env, 0),
                                        _mode(scenario.port_b, env, 1))
    pump = per_step(scenario.supply_flow, n, "setup.supply_flow", rig["supply.flow_reference"])
    if scenario.supply == "off":
        pump[:] = 0.0
    x = _initial_state(rig, scenario, float(pump[0]))
    ports, meters = _noise(rig, n, dt, seed)
    env_kind, env_params, env_state = _environment_arrays(env)
    out, env_out = np.empty((n, len(TRACE_COLUMNS))), np.zeros((n, MAX_SIGNALS))
    starved = np.full((2, 2), -1, dtype=np.int64)
    temperature = scenario.initial_temperature_c
    status = run_compiled(
        bench_params(rig), servo_params(rig, temperature), control_params(rig, temperature), x,
        int(round(dt / rig["numerics.plant_substep"])),
        np.array([rig["sensors.pressure_full_scale"], rig["sensors.adc_resolution"]]),
        np.array([_meter_coefficient(rig), rig["flow_meter.zero_offset"],
                  rig["flow_meter.transition_pressure"]]),
        np.array([mode_a, mode_b], dtype=np.int64), np.array([env_a, env_b]),
        per_step(scenario.port_a.reference, n, "ports.a.reference", math.nan),
        per_step(scenario.port_b.reference, n, "ports.b.reference", math.nan),
        per_step(scenario.valve_command, n, "valve.command", 6.0), pump, ports, meters,
        max(1, int(round(rig["servo_supply.starved_time"] / dt))), env_kind, env_params,
        env_state, out, env_out, starved)
    if status >= 0:
        raise SimulationError(f"the simulation diverged at t = {status * dt:.3f} s "
                              "(non-finite plant state)")
    _raise_if_starved(rig, starved, dt)
    return trace_frame(out, env_out, env, rig, seed, columns=TRACE_COLUMNS)


def _raise_if_starved(rig, starved: np.ndarray, dt: float) -> None:
    """:class:`NotEmulated` naming the first starved port, when, for how long, and why."""
    hungry = [j for j in range(2) if starved[j, 0] >= 0]
    if not hungry:
        return
    j = min(hungry, key=lambda i: starved[i, 0])
    feed = _supply_pressure(rig) / 1e5
    if rig.extra_supply:
        why = (f"the extra supply ({feed:.0f} bar) cannot pass the demanded flow through a "
               "fully open supply valve")
    else:
        why = (f"the supply valves are fed by the charge supply only ({feed:.0f} bar; "
               "servo_supply.extra_supply = 0): an over-running load, or a port pressure to "
               "be built above it, needs the extra supply (thesis p. 12, ch. VII)")
    raise NotEmulated(
        f"not emulated by {rig.name}: port {PORT_NAMES[j]} needed more flow into it than its "
        f"supply valve could pass, {starved[j, 1] * dt * 1e3:.0f} ms at most in a row, first "
        f"from t = {starved[j, 0] * dt:.3f} s (limit servo_supply.starved_time = "
        f"{rig['servo_supply.starved_time'] * 1e3:.0f} ms); {why}")
