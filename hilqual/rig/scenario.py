"""The rig's Python API: say what each port does, run, get the trace.

>>> from hilqual.rig import load_rig, simulate, Scenario, PortSetup  # simulate: hilqual.rig.twin
>>> rig = load_rig()                                    # the thesis rig
>>> scenario = Scenario(duration_s=1.0, port_a=PortSetup("speed", 30.0))  # 30 rad/s
>>> trace = simulate(rig, scenario, seed=0)             # pandas DataFrame, 1 kHz, SI columns

A port is in ``pressure`` control (reference [Pa]), ``speed`` control (reference [rad/s]),
open-loop ``torque`` (reference [N*m]), ``off`` (no torque), or ``environment`` (the
environment model writes its reference and chooses pressure or speed).  References, the valve
command [V], the pulse-compensation switch, the supply flow reference [m^3/s] and bench flows
[m^3/s] are constants or arrays sampled at the controller step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import pandas as pd

from hilqual.errors import InputError, SimulationError
from hilqual.rig.controllers import (
    DESIGN_P1,
    DESIGN_P2,
    DESIGN_P3,
    MODE_OFF,
    MODE_PRESSURE,
    MODE_SPEED,
    MODE_TORQUE,
    ControlParams,
    Tables,
)
from hilqual.rig.engine import (
    MAX_SIGNALS,
    N_COMMANDS,
    TRACE_COLUMNS,
    Loop,
    LoopState,
    Sensors,
    Setup,
    StepInputs,
    Timing,
    initial_loop_state,
    run_steps,
)
from hilqual.rig.params import RigParameters
from hilqual.rig.plant import (COMP_A, COMP_B, MOOG_X, P_A, P_B, P_GAL, P_UP, Q_TURB, RC_A, RC_B, RC_GAL, RC_UP, W_A, W_B,
                               initial_state, plant_params)
from hilqual.rig.integrator import substep_constants
from hilqual.rig.sensors import N_PRESSURE_SENSORS, has_read_out_noise, pressure_noise
from hilqual.series import per_step

__all__ = ["PortSetup", "Scenario", "run_scenario", "control_params", "nominal_tables", "DESIGNS", "MODES",
           "PreparedRun", "prepare_run", "trace_frame", "loop_with"]

MODES = {"off": MODE_OFF, "pressure": MODE_PRESSURE, "speed": MODE_SPEED, "torque": MODE_TORQUE}
DESIGNS = {"P1": DESIGN_P1, "P2": DESIGN_P2, "P3": DESIGN_P3}


@dataclass(frozen=True)
class PortSetup:
    """What the motor unit on one work port does.

    Attributes
    ----------
    mode : str
        ``pressure`` | ``speed`` | ``torque`` | ``off`` | ``environment``.
    reference : float or array, optional
        [Pa], [rad/s] or [N*m] by mode; one value or one per controller step.
    initial_pressure : float, optional
        Hose pressure at t = 0 [Pa] (gauge); default 0, or for an ``environment`` port the
        pressure that holds the environment's initial state (e.g. the boom's weight).
    initial_speed : float, optional
        Motor speed at t = 0 [rad/s]; default 0 (at rest).
    """

    mode: str = "off"
    reference: Any = None
    initial_pressure: float | None = None
    initial_speed: float = 0.0


@dataclass(frozen=True)
class Scenario:
    """One run of the rig: port setups, valve command, supply and environment.

    Attributes
    ----------
    duration_s : float  [s]
    port_a, port_b : PortSetup  (A = rod side, B = cap side)
    valve_command : float or array  [V] (6 neutral)
    pressure_design : str  ``P1`` | ``P2`` | ``P3``
    pulse_compensation : bool or array  (Fig. 31)
    supply : str  ``regulated`` (Moog held at the flow reference) | ``off``
    supply_flow : float or array, optional  [m^3/s]; default the rig's ``supply.flow_reference``
    environment : hilqual.environments.Environment, optional
    initial_temperature_c : float, optional  [degC]; default the rig's
    bench_flow_a, bench_flow_b : float or array, optional  [m^3/s] a bench source on the port
        in place of the valve (the circuit of thesis Fig. 12): an ideal flow source, or with
        ``bench_supply_pressure_x`` a fixed valve opening from that supply pressure [Pa], sized
        so that it passes ``bench_flow_x`` at the port's initial pressure
    bench_supply_pressure_a, bench_supply_pressure_b : float, optional  [Pa]
    bench_regulated_a, bench_regulated_b : bool  the bench valve's opening set each controller
        step to pass ``bench_flow_x`` at the measured drop from ``bench_supply_pressure_x``
        (the flow controller's feed-forward, thesis p. 59) instead of held fixed
    """

    duration_s: float
    port_a: PortSetup = field(default_factory=PortSetup)
    port_b: PortSetup = field(default_factory=PortSetup)
    valve_command: Any = 6.0
    pressure_design: str = "P3"
    pulse_compensation: Any = False
    supply: str = "regulated"
    supply_flow: Any = None
    environment: Any = None
    initial_temperature_c: float | None = None
    bench_flow_a: Any = None
    bench_flow_b: Any = None
    bench_supply_pressure_a: float | None = None
    bench_supply_pressure_b: float | None = None
    bench_regulated_a: bool = False
    bench_regulated_b: bool = False


def _bilinear_pole(cutoff: float, dt: float) -> float:
    """Pole of a first-order Butterworth low-pass of ``cutoff`` [Hz] at step ``dt`` [s] by the
    bilinear transform with prewarping (MATLAB ``butter(1, 2 cutoff dt)``)."""
    k = math.tan(math.pi * cutoff * dt)
    return (1.0 - k) / (1.0 + k)


def control_params(rig: RigParameters) -> ControlParams:
    """Controller constants from a rig (SI)."""
    v = rig.values
    dt = v["timing"]["controller_step"]
    sc, pc, fc = v["speed_controller"], v["pressure_controller"], v["flow_controller"]
    return ControlParams(
        dt=dt,
        torque_limit=v["amplifier"]["torque_limit"],
        speed_kp=sc["kp"], speed_ki=sc["ki"], speed_kd=sc["kd"],
        speed_deriv_alpha=math.exp(-2.0 * math.pi * sc["derivative_cutoff"] * dt),
        leakage_compensation=sc["leakage_compensation"],
        p1_kp=pc["p1_kp"], p1_ki=pc["p1_ki"], p1_kd=pc["p1_kd"], p2_kd=pc["p2_kd"],
        p3_kp=pc["p3_kp"], p3_kd=pc["p3_kd"],
        pressure_filter_pole=_bilinear_pole(pc["derivative_cutoff"], dt),
        low_speed_threshold=pc["low_speed_threshold"],
        pulse_threshold=pc["pulse_threshold"], pulse_torque=pc["pulse_torque"],
        pulse_steps=float(round(pc["pulse_duration"] / dt)),
        flow_kp=fc["kp"], flow_ki=fc["ki"], orifice_correction_rate=fc["orifice_correction_rate"],
        source_pressure=v["supply"]["source_pressure"],
        transition_pressure=v["valve"]["transition_pressure"],
    )


def nominal_tables(rig: RigParameters) -> Tables:
    """Tables from the nameplate alone (torque = k_d p, no leakage, rated Moog gain).

    What a controller would start from before any calibration run; the calibration runs of
    :mod:`hilqual.rig.calibration` replace them.
    """
    kd = rig["gear_motor.displacement"]
    pressure_grid = np.array([0.0, 2.0e7])
    speed_grid = np.array([-1.0, 1.0])
    temperature_grid = np.array([rig["thermal.initial_temperature"]])
    torque = np.broadcast_to(kd * pressure_grid, (1, 2, 2)).copy()
    sup = rig.section("supply")
    return Tables(
        pressure_grid=pressure_grid, speed_grid=speed_grid, temperature_grid=temperature_grid,
        torque=torque, floor_pressure=np.zeros(2), low_speed_adjustment=np.zeros(2),
        bench_torque=kd * pressure_grid,
        leakage_speed_per_pa=0.0,
        moog_gain=sup["moog_rated_flow"] / math.sqrt(sup["moog_rated_pressure_drop"]),
        orifice_coefficient=sup["flow_reference"] / math.sqrt(sup["orifice_pressure_drop"]),
    )


def _supply_equilibrium(rig: RigParameters, x: np.ndarray, flow: float) -> None:
    """Start the supply near its neutral-valve steady state (bypass carrying the flow)."""
    p_gal = rig["valve.standby_pressure"] + flow / rig["valve.bypass_gain"]
    p_up = p_gal + rig["supply.orifice_pressure_drop"] * (flow / rig["supply.flow_reference"]) ** 2
    gain = rig["supply.moog_rated_flow"] / math.sqrt(rig["supply.moog_rated_pressure_drop"])
    x[P_GAL], x[RC_GAL], x[P_UP], x[RC_UP] = p_gal, p_gal, p_up, p_up
    x[COMP_A] = x[COMP_B] = p_gal  # closed metering edges: the compensators stand open
    x[MOOG_X] = min(1.0, flow / (gain * math.sqrt(rig["supply.source_pressure"] - p_up)))
    x[Q_TURB] = flow


def _port_mode(port: PortSetup, env, index: int, name: str) -> tuple[int, bool]:
    if port.mode == "environment":
        if env is None:
            raise InputError("mode 'environment' needs an environment", key=f"{name}.mode")
        return MODES[env.port_modes[index]], True
    if port.mode not in MODES:
        raise InputError(f"unknown port mode {port.mode!r} (allowed: {', '.join(MODES)}, environment)",
                         key=f"{name}.mode")
    if port.mode != "off" and port.reference is None:
        raise InputError(f"mode {port.mode!r} needs a reference", key=f"{name}.reference")
    return MODES[port.mode], False


def _bench(scenario: Scenario, x: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-step bench inputs of ports A and B, their supply pressures and whether each valve is
    regulated (see plant._bench_source and engine.closed_loop_step)."""
    values, supplies, regulated = [], [], []
    for name, flow, supply, ip, reg in (
            ("bench_flow_a", scenario.bench_flow_a, scenario.bench_supply_pressure_a, P_A, scenario.bench_regulated_a),
            ("bench_flow_b", scenario.bench_flow_b, scenario.bench_supply_pressure_b, P_B, scenario.bench_regulated_b)):
        series = per_step(flow, n, name, math.nan)
        if reg and supply is None:
            raise InputError("a regulated bench valve needs a supply pressure", key=name)
        if supply is not None:
            drop = supply - x[ip]
            if not drop > 0:
                raise InputError(f"bench supply pressure {supply:g} Pa must exceed the port's initial pressure", key=name)
            if not reg:  # orifice coefficient passing the flow at the initial pressure
                series = series / math.sqrt(drop)
        values.append(series)
        supplies.append(0.0 if supply is None else float(supply))
        regulated.append(bool(reg))
    return values[0], values[1], np.array(supplies), np.array(regulated)


class PreparedRun(NamedTuple):
    """A scenario made ready for the compiled loop: its constants, inputs and start state."""

    loop: Loop
    inputs: StepInputs
    state: LoopState
    n_steps: int
    environment: Any  # hilqual.environments.Environment or None


def _check_scenario(scenario: Scenario) -> None:
    if not scenario.duration_s > 0 or not math.isfinite(scenario.duration_s):
        raise InputError(f"duration must be a positive number of seconds, got {scenario.duration_s!r}", key="duration")
    _port_mode(scenario.port_a, scenario.environment, 0, "ports.a")
    _port_mode(scenario.port_b, scenario.environment, 1, "ports.b")
    if scenario.pressure_design not in DESIGNS:
        raise InputError(f"unknown pressure controller {scenario.pressure_design!r} (P1, P2 or P3)", key="setup.pressure_controller")
    if scenario.supply not in ("regulated", "off"):
        raise InputError(f"unknown supply mode {scenario.supply!r} (regulated or off)", key="setup.supply")


def _start_state(rig: RigParameters, scenario: Scenario, flow_ref: np.ndarray) -> np.ndarray:
    """Plant state at t = 0: ports at their initial pressures and speeds, supply at equilibrium."""
    env = scenario.environment
    x = initial_state(rig, scenario.initial_temperature_c)
    held = env.initial_port_pressures() if env is not None else (0.0, 0.0)
    for port, index, ip, irc, iw in ((scenario.port_a, 0, P_A, RC_A, W_A),
                                     (scenario.port_b, 1, P_B, RC_B, W_B)):
        default = held[index] if port.mode == "environment" else 0.0
        x[ip] = x[irc] = default if port.initial_pressure is None else port.initial_pressure
        x[iw] = float(port.initial_speed)
    if scenario.supply == "regulated":
        _supply_equilibrium(rig, x, float(flow_ref[0]))
    return x


def _timing(rig: RigParameters) -> Timing:
    """The loop's clocks in controller steps (thesis p. 57)."""
    dt = rig["timing.controller_step"]
    amp = rig.section("amplifier")
    n_clk, n_cmd, n_spd, n_off = (int(round(amp[k] / dt)) for k in
                                  ("clock_period", "command_latency", "speed_latency", "speed_sample_offset"))
    return Timing(dt=dt, n_sub=int(round(dt / rig["timing.plant_substep"])), clock=n_clk, command_latency=n_cmd,
                  speed_latency=n_spd, speed_offset=n_off, ring=n_clk + max(n_cmd, n_spd) + 1)


def _sensors(rig: RigParameters) -> Sensors:
    sensors = rig.section("sensors")
    return Sensors(pressure_full_scale=sensors["pressure_full_scale"], pressure_quantum=sensors["adc_resolution"],
                   speed_quantum=rig["amplifier.speed_resolution"],
                   temperature_quantum=sensors["temperature_resolution"])


def _setup(scenario: Scenario, bench_supply: np.ndarray, bench_regulated: np.ndarray) -> Setup:
    env = scenario.environment
    mode_a, env_a = _port_mode(scenario.port_a, env, 0, "ports.a")
    mode_b, env_b = _port_mode(scenario.port_b, env, 1, "ports.b")
    if env is not None:
        env_kind, env_params = int(env.kind), np.asarray(env.params_array(), float)
    else:
        env_kind, env_params = 0, np.zeros(1)
    return Setup(modes=np.array([mode_a, mode_b], dtype=np.int64), env_ref=np.array([env_a, env_b]),
                 design=DESIGNS[scenario.pressure_design], supply_on=scenario.supply == "regulated",
                 bench_supply=bench_supply, bench_regulated=bench_regulated, env_kind=env_kind,
                 env_params=env_params)


def _plant(rig: RigParameters, timing: Timing):
    """The compiled plant's parameters and its sub-step constants (they go together)."""
    plant = plant_params(rig)
    return plant, substep_constants(plant, timing.dt / timing.n_sub)


def _read_out_noise(rig: RigParameters, n: int, dt: float, seed: int) -> np.ndarray:
    """The pressure read-out noise, (n, 4) C-ordered [Pa].  A rig with none of it (the quiet
    rig of H1's re-run) would draw ±0 noise, which the read-out's range and a positive A/D
    quantum turn into the same +0 reading as no noise: zeros then, nothing drawn."""
    if rig.section("sensors")["adc_resolution"] > 0 and not has_read_out_noise(rig):
        return np.zeros((n, N_PRESSURE_SENSORS))
    return np.ascontiguousarray(pressure_noise(rig, n, dt, seed).T)


def prepare_run(rig: RigParameters, scenario: Scenario, seed: int, tables: Tables) -> PreparedRun:
    """Everything the compiled loop needs for ``scenario``, at t = 0 (see :func:`run_scenario`)."""
    dt = rig["timing.controller_step"]
    _check_scenario(scenario)
    n = int(round(scenario.duration_s / dt))
    env = scenario.environment
    flow_ref = per_step(scenario.supply_flow, n, "setup.supply_flow", rig["supply.flow_reference"])
    x = _start_state(rig, scenario, flow_ref)
    timing = _timing(rig)
    bench_a, bench_b, bench_supply, bench_regulated = _bench(scenario, x, n)
    inputs = StepInputs(
        ref_a=per_step(scenario.port_a.reference, n, "ports.a.reference", math.nan),
        ref_b=per_step(scenario.port_b.reference, n, "ports.b.reference", math.nan),
        valve=per_step(scenario.valve_command, n, "valve.command", 6.0),
        pulse=per_step(scenario.pulse_compensation, n, "setup.pulse_compensation", 0.0),
        flow_ref=flow_ref, bench_a=bench_a, bench_b=bench_b,
        noise=_read_out_noise(rig, n, dt, seed),
        command=np.full((n, N_COMMANDS), math.nan))
    env_state = np.asarray(env.initial_state(), float).copy() if env is not None else np.zeros(1)
    plant, substep = _plant(rig, timing)
    loop = Loop(plant, control_params(rig), tables, timing, _sensors(rig), _setup(scenario, bench_supply, bench_regulated), substep)
    return PreparedRun(loop, inputs, initial_loop_state(x, timing.ring, env_state), n, env)


def loop_with(loop: Loop, rig: RigParameters, environment=None) -> Loop:
    """``loop``'s constants for another rig (and environment), its timing, modes and tables kept.

    For a what-if at a frozen operating point (:mod:`hilqual.analysis.sensitivity`).
    """
    setup = loop.setup
    if environment is not None:
        setup = setup._replace(env_params=np.asarray(environment.params_array(), float))
    plant, substep = _plant(rig, loop.timing)
    return loop._replace(plant=plant, control=control_params(rig), sensors=_sensors(rig), setup=setup,
                         substep=substep)


def trace_frame(out: np.ndarray, env_out: np.ndarray, environment, rig: RigParameters, seed: int,
                columns=TRACE_COLUMNS) -> pd.DataFrame:
    """The recorded rows as the trace DataFrame (environment signals prefixed ``env_``);
    ``columns``: the rig's own trace columns (the servo-valve rig's differ)."""
    trace = pd.DataFrame(out, columns=list(columns), copy=False)
    names = [f"env_{name}" for name in environment.signal_names] if environment is not None else []
    if names and len(set(names)) == len(names) and not set(names) & set(trace.columns):
        # the environment's columns as one block of contiguous rows -- each column as
        # inserting it alone would hold it -- made at once (inserting them one by one took a
        # 14 s record 1-2.5 ms)
        block = np.ascontiguousarray(env_out[:, 2:2 + len(names)].T)
        trace = pd.concat([trace, pd.DataFrame(block.T, columns=names, copy=False)], axis=1)
    else:
        for j, name in enumerate(names):
            trace[name] = env_out[:, 2 + j]
    trace.attrs.update({"rig": rig.name, "rig_sha256": rig.sha256, "seed": int(seed)})
    return trace


def run_scenario(rig: RigParameters, scenario: Scenario, *, tables: Tables, seed: int = 0) -> pd.DataFrame:
    """Run the simulated rig with these controller tables and return its 1 kHz trace.

    :func:`hilqual.rig.simulate` is the same with the rig's calibrated tables found for you.

    Parameters
    ----------
    rig : RigParameters
    scenario : Scenario
    tables : Tables
        Controller lookup tables (:func:`hilqual.rig.calibration.calibrated_tables`, or
        :func:`nominal_tables` before any calibration run).
    seed : int
        Seeds the sensor noise only: the same seed gives the same trace bit for bit.

    Returns
    -------
    pandas.DataFrame
        Columns of :data:`hilqual.rig.engine.TRACE_COLUMNS` (SI, unit suffixes), then the
        environment's signals prefixed ``env_``.  ``attrs`` hold the rig name and hash and the
        seed.

    Raises
    ------
    SimulationError
        If the plant state becomes non-finite.
    """
    run = prepare_run(rig, scenario, seed, tables)
    out = np.empty((run.n_steps, len(TRACE_COLUMNS)))
    env_out = np.zeros((run.n_steps, MAX_SIGNALS))
    status = run_steps(run.loop, run.inputs, 0, run.state, out, env_out)
    if status >= 0:
        raise SimulationError(f"the simulation diverged at t = {status * run.loop.timing.dt:.3f} s (non-finite plant state)")
    return trace_frame(out, env_out, run.environment, rig, seed)
