"""The fixed-step engine: controllers, environment and amplifier at 1 ms, plant sub-steps.

The closed loop is one compiled function of explicit values (python-control ``nlsys``
style): :func:`closed_loop_step` advances a :class:`LoopState` by one controller
step k (time t_k) under the constants of a :class:`Loop` and the step's :class:`StepInputs`:

1. the sensors read the plant (RC-filtered pressure + noise, quantised); the amplifier
   samples the shaft speed on its clock (``speed_offset`` after its tick) and the
   controller sees that sample ``speed_latency`` later (thesis p. 57);
2. the environment model steps on the measured signals and writes port references;
3. each port's controller (pressure P1/P2/P3, speed, open-loop torque, or off) computes a
   torque command; the flow controller a Moog command;
4. on an amplifier tick the command is latched and applied ``command_latency`` later
   (4 ms clock, 4 ms latency: with the 1 ms sampling, the 9 ms of Fig. 37 emerges);
5. the plant is integrated to t_{k+1} with the inputs held.

:func:`run_steps` calls it once per step and records the trace row; the linearisation
(:mod:`hilqual.analysis`) calls the very same function.  A command override (``StepInputs.
command``, NaN = the controller's own) opens a loop at the torque or Moog command, and a
quantum of 0 makes a quantiser the identity (for a Jacobian).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from hilqual.environments.dispatch import MAX_SIGNALS, environment_step
from hilqual.rig.controllers import (
    MODE_PRESSURE,
    MODE_SPEED,
    MODE_TORQUE,
    NCS,
    ControlParams,
    Tables,
    flow_control,
    pressure_control,
    speed_control,
)
from hilqual.rig.plant import (
    NAUX,
    NJ,
    NU,
    NX,
    P_A,
    P_B,
    Q_TURB,
    RC_A,
    RC_B,
    RC_GAL,
    RC_UP,
    SPOOL,
    TEMP,
    TH_A,
    TH_B,
    TQ_A,
    TQ_B,
    U_BENCH_A,
    U_BENCH_B,
    U_BENCH_PS_A,
    U_BENCH_PS_B,
    U_MOOG,
    U_TQ_A,
    U_TQ_B,
    U_VALVE,
    W_A,
    W_B,
    X_PPORT_A,
    X_PPORT_B,
    X_Q_A,
    X_Q_B,
    X_Q_MOOG,
    P_GAL,
    PlantParams,
)
from hilqual.rig.integrator import SubStep, advance
from hilqual.rig.sensors import quantize

__all__ = ["TRACE_COLUMNS", "MAX_SIGNALS", "Timing", "Sensors", "Setup", "Loop", "StepInputs",
           "LoopState", "Work", "closed_loop_step", "run_steps", "initial_loop_state",
           "new_work", "copy_state", "N_COMMANDS"]

#: Trace columns written by the compiled loop, in order (docs/CONTRACTS.md).
TRACE_COLUMNS = (
    "time_s",
    "pressure_a_pa", "pressure_b_pa", "pressure_true_a_pa", "pressure_true_b_pa",
    "pressure_hose_a_pa", "pressure_hose_b_pa",
    "speed_a_rad_s", "speed_b_rad_s", "speed_meas_a_rad_s", "speed_meas_b_rad_s",
    "torque_cmd_a_nm", "torque_cmd_b_nm", "torque_a_nm", "torque_b_nm",
    "ref_pressure_a_pa", "ref_pressure_b_pa", "ref_speed_a_rad_s", "ref_speed_b_rad_s",
    "flow_a_m3_s", "flow_b_m3_s",
    "valve_cmd_v", "spool_pos", "supply_pressure_pa", "pressure_upstream_pa", "supply_flow_m3_s",
    "flow_orifice_m3_s", "flow_turbine_m3_s", "moog_cmd", "oil_temp_c",
    "torque_amp_a_nm", "torque_amp_b_nm",
)
_COL = {name: i for i, name in enumerate(TRACE_COLUMNS)}
C_T, C_PA, C_PB, C_PTA, C_PTB, C_PHA, C_PHB = 0, 1, 2, 3, 4, 5, 6
C_WA, C_WB, C_WMA, C_WMB, C_TCA, C_TCB, C_TA, C_TB = 7, 8, 9, 10, 11, 12, 13, 14
C_RPA, C_RPB, C_RWA, C_RWB, C_QA, C_QB = 15, 16, 17, 18, 19, 20
C_U, C_S, C_PS, C_PU, C_QS, C_QO, C_QT, C_M, C_TEMP = 21, 22, 23, 24, 25, 26, 27, 28, 29
C_TAA, C_TAB = 30, 31
NCOL = len(TRACE_COLUMNS)
if _COL["torque_amp_b_nm"] != C_TAB:  # pragma: no cover - the layout above and the names agree
    raise RuntimeError("TRACE_COLUMNS and the column indices disagree")

#: command overrides: torque commands of ports A, B [N*m], Moog command [-1..1]
CMD_A, CMD_B, CMD_MOOG = 0, 1, 2
N_COMMANDS = 3
#: what one step leaves in ``Work.signals`` (the trace row's non-state part)
(G_P_A, G_P_B, G_P_UP, G_TEMP, G_TURBINE, G_W_A, G_W_B, G_REF_A, G_REF_B, G_CMD_A, G_CMD_B,
 G_MOOG, G_Q_ORIFICE, G_TQ_AMP_A, G_TQ_AMP_B, G_PPORT_A, G_PPORT_B, G_Q_A, G_Q_B, G_Q_MOOG) = range(20)
N_SIGNALS = 20


class Timing(NamedTuple):
    """Clocks of the loop: the controller step [s] and the amplifier's in steps of it."""

    dt: float  # controller step [s]
    n_sub: int  # plant sub-steps per controller step
    clock: int  # amplifier clock period [steps]
    command_latency: int  # command latched -> torque applied [steps]
    speed_latency: int  # speed sampled -> reported to the controller [steps]
    speed_offset: int  # encoder sample instant after the tick [steps]
    ring: int  # length of the amplifier's ring buffers [steps]


class Sensors(NamedTuple):
    """Read-out of the sensors: range and quanta (a quantum of 0 reads without quantising)."""

    pressure_full_scale: float  # [Pa]
    pressure_quantum: float  # A/D quantum [Pa]
    speed_quantum: float  # amplifier speed word [rad/s]
    temperature_quantum: float  # [K]


class Setup(NamedTuple):
    """What the ports, the supply and the environment do in this run."""

    modes: np.ndarray  # int64[2] controller mode of ports A, B
    env_ref: np.ndarray  # bool[2] the port's reference comes from the environment
    design: int  # pressure controller design (1, 2, 3)
    supply_on: bool  # the flow controller regulates the Moog valve
    bench_supply: np.ndarray  # float64[2] bench supply pressures of ports A, B [Pa] (<= 0: ideal source)
    bench_regulated: np.ndarray  # bool[2] the bench valve's opening follows the measured drop
    env_kind: int  # environment kind (0: none)
    env_params: np.ndarray  # float64[:] environment parameters


class Loop(NamedTuple):
    """The constants of one closed-loop run."""

    plant: PlantParams
    control: ControlParams
    tables: Tables
    timing: Timing
    sensors: Sensors
    setup: Setup
    substep: SubStep  # the plant's sub-step constants (integrator.substep_constants(plant, dt / n_sub))


class StepInputs(NamedTuple):
    """Inputs per controller step (row i is the step's; SI)."""

    ref_a: np.ndarray  # float64[n] port A reference [Pa], [rad/s] or [N*m] by mode
    ref_b: np.ndarray  # float64[n]
    valve: np.ndarray  # float64[n] valve command [V]
    pulse: np.ndarray  # float64[n] pulse compensation on (> 0.5)
    flow_ref: np.ndarray  # float64[n] supply flow reference [m^3/s]
    bench_a: np.ndarray  # float64[n] bench source on port A (NaN: the valve feeds it)
    bench_b: np.ndarray  # float64[n]
    noise: np.ndarray  # float64[n, 4] pressure read-out noise [Pa] (A, B, upstream, gallery)
    command: np.ndarray  # float64[n, 3] command overrides (NaN: the controller's own)


class LoopState(NamedTuple):
    """The whole closed-loop state between two controller steps (arrays, updated in place)."""

    x: np.ndarray  # float64[NX] plant state (hilqual.rig.plant.STATE_NAMES)
    cs: np.ndarray  # float64[2, NCS] port controllers' states
    fs: np.ndarray  # float64[2] flow controller's state
    torque_ring: np.ndarray  # float64[2, ring] latched torque commands, by absolute step mod ring [N*m]
    speed_ring: np.ndarray  # float64[2, ring] reported speeds, by absolute step mod ring [rad/s]
    angle_prev: np.ndarray  # float64[2] encoder angles at the previous speed sample [rad]
    env_state: np.ndarray  # float64[:] environment state


class Work(NamedTuple):
    """Scratch arrays of a step, and what it leaves for the trace."""

    u: np.ndarray  # float64[NU] plant inputs held over the step
    dx: np.ndarray
    jac: np.ndarray
    aux: np.ndarray  # algebraic plant outputs at the start of the step
    aux_scratch: np.ndarray
    measured: np.ndarray  # float64[5] what the environment measures
    env_signals: np.ndarray  # float64[MAX_SIGNALS] the environment's out buffer
    signals: np.ndarray  # float64[N_SIGNALS] the step's signals (G_*)


def initial_loop_state(x: np.ndarray, ring: int, env_state: np.ndarray) -> LoopState:
    """The loop state at t = 0: controllers, flow controller and amplifier at rest."""
    return LoopState(x=x, cs=np.zeros((2, NCS)), fs=np.zeros(2), torque_ring=np.zeros((2, ring)),
                     speed_ring=np.zeros((2, ring)), angle_prev=np.array([x[TH_A], x[TH_B]]),
                     env_state=env_state)


def copy_state(state: LoopState) -> LoopState:
    """An independent copy of a loop state."""
    return LoopState(*(np.array(a, copy=True) for a in state))


@njit(cache=True, error_model="numpy")
def new_work():
    """Fresh scratch arrays for :func:`closed_loop_step`."""
    return Work(np.zeros(NU), np.zeros(NX), np.zeros(NJ), np.zeros(NAUX), np.zeros(NAUX),
                np.zeros(5), np.zeros(MAX_SIGNALS), np.zeros(N_SIGNALS))


@njit(cache=True, inline="always", error_model="numpy")
def _quantized(value, quantum):
    """``quantize`` for a positive quantum; the identity for 0 (for a Jacobian)."""
    if quantum > 0.0:
        return quantize(value, quantum)
    return value


@njit(cache=True, inline="always", error_model="numpy")
def _read_pressure(true_filtered, noise, full_scale, quantum):
    """Transducer read-out: range 0..full scale, then the A/D quantum [Pa]."""
    v = min(max(true_filtered + noise, 0.0), full_scale)
    return _quantized(v, quantum)


@njit(cache=True, inline="always", error_model="numpy")
def _controller(mode, C, tables, cs, design, pulse_on, ref, p_meas, w_meas, temp):
    if mode == MODE_PRESSURE:
        return pressure_control(C, tables, cs, design, pulse_on, ref, p_meas, w_meas, temp)
    if mode == MODE_SPEED:
        return speed_control(C, tables, cs, ref, w_meas, p_meas)
    if mode == MODE_TORQUE:
        return min(C.torque_limit, max(-C.torque_limit, ref))
    return 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _override(own, value):
    """The command applied: ``value`` when given (an opened loop), else the controller's own."""
    return own if math.isnan(value) else value


@njit(cache=True, inline="always", error_model="numpy")
def _ring_fill(ring_row, start, count, value):
    """``ring_row[(start + j) % len] = value`` for j < count, ``0 <= start < len`` (no division)."""
    n = ring_row.shape[0]
    slot = start
    for _ in range(count):
        ring_row[slot] = value
        slot += 1
        if slot == n:
            slot = 0


@njit(cache=True, inline="always", error_model="numpy")
def _sample_encoders(timing, speed_quantum, k, phase, slot, x, angle_prev, speed_ring):
    """Amplifier clock: at its sample instant the speed word enters the speed ring (p. 57).
    ``phase = k % clock``, ``slot = k % ring``."""
    n_clk, ring = timing.clock, timing.ring
    if k >= timing.speed_offset and phase == timing.speed_offset % n_clk:
        start = (slot + timing.speed_latency) % ring
        for port, ith in ((0, TH_A), (1, TH_B)):
            # digital speed: encoder angle increment over the amplifier cycle
            sample = _quantized((x[ith] - angle_prev[port]) / (n_clk * timing.dt), speed_quantum)
            angle_prev[port] = x[ith]
            _ring_fill(speed_ring[port], start, n_clk, sample)


@njit(cache=True, inline="always", error_model="numpy")
def _latch_torques(timing, phase, slot, torque_ring, cmd_a, cmd_b):
    """Amplifier tick: latch both commands, applied after the command latency."""
    if phase == 0:
        start = (slot + timing.command_latency) % timing.ring
        _ring_fill(torque_ring[0], start, timing.clock, cmd_a)
        _ring_fill(torque_ring[1], start, timing.clock, cmd_b)


@njit(cache=True, inline="always", error_model="numpy")
def _bench_opening(value, supply_pressure, regulated, pressure_meas, P):
    """The bench input of a port for this step (see plant._bench_source).

    A regulated bench valve is set to pass the bench flow ``value`` [m^3/s] at the drop from
    its supply to the port's measured pressure [Pa]: the flow controller's feed-forward on the
    Moog's pressure drop (thesis p. 59, Fig. 39), held over the step; its orifice coefficient
    [m^3/(s*Pa^0.5)] is returned.  Otherwise ``value`` as it is.
    """
    if not regulated:
        return value
    drop = max(supply_pressure - pressure_meas, P.transition_pressure)
    return value / math.sqrt(drop)


# No array is allocated here, so the step runs without numba's reference counting
# (``_nrt=False``, as numba's own hot string helpers do): with it, unpacking the tuples'
# arrays every step cost a quarter of the run time (benchmarks/bench_engine.py).
@njit(cache=True, _nrt=False, error_model="numpy")
def closed_loop_step(loop, inputs, i, k, state, work):
    """Advance the closed loop by one controller step (sensors -> environment -> controllers
    -> amplifier -> plant).

    Parameters
    ----------
    loop : Loop
    inputs : StepInputs  (row ``i`` is this step's)
    i : int  row of ``inputs``
    k : int  absolute step number (t_k = k dt): the amplifier's clock phase
    state : LoopState  updated in place to t_{k+1}
    work : Work  scratch; ``work.signals`` holds the step's signals (G_*) afterwards

    Returns
    -------
    bool : False if the plant state became non-finite.
    """
    P, C, tables, timing, sensors, setup, _ = loop
    x, cs, fs, torque_ring, speed_ring, angle_prev, env_state = state
    u, dx, jac, aux, aux_scratch, measured, env_signals, sig = work
    noise, command = inputs.noise, inputs.command
    dt = timing.dt
    ring = timing.ring
    # 1. sensors
    full_scale, p_quantum = sensors.pressure_full_scale, sensors.pressure_quantum
    p_a = _read_pressure(x[RC_A], noise[i, 0], full_scale, p_quantum)
    p_b = _read_pressure(x[RC_B], noise[i, 1], full_scale, p_quantum)
    p_up = _read_pressure(x[RC_UP], noise[i, 2], full_scale, p_quantum)
    p_gal = _read_pressure(x[RC_GAL], noise[i, 3], full_scale, p_quantum)
    temp = _quantized(x[TEMP], sensors.temperature_quantum)
    turbine = x[Q_TURB]
    phase, slot = k % timing.clock, k % ring
    _sample_encoders(timing, sensors.speed_quantum, k, phase, slot, x, angle_prev, speed_ring)
    w_a = speed_ring[0, slot]
    w_b = speed_ring[1, slot]
    # 2. environment
    valve = inputs.valve[i]
    ra, rb = inputs.ref_a[i], inputs.ref_b[i]
    if setup.env_kind != 0:
        measured[0], measured[1], measured[2], measured[3], measured[4] = p_a, p_b, w_a, w_b, valve
        environment_step(setup.env_kind, setup.env_params, env_state, measured, env_signals, dt)
        if setup.env_ref[0]:
            ra = env_signals[0]
        if setup.env_ref[1]:
            rb = env_signals[1]
    # 3. controllers
    pulse_on = inputs.pulse[i] > 0.5
    cmd_a = _controller(setup.modes[0], C, tables, cs[0], setup.design, pulse_on, ra, p_a, w_a, temp)
    cmd_b = _controller(setup.modes[1], C, tables, cs[1], setup.design, pulse_on, rb, p_b, w_b, temp)
    moog, q_orifice = 0.0, 0.0
    if setup.supply_on:
        moog, q_orifice = flow_control(C, tables, fs, inputs.flow_ref[i], p_up, p_gal, turbine)
    # 4. amplifier: latch on its tick, apply after the command latency
    _latch_torques(timing, phase, slot, torque_ring, _override(cmd_a, command[i, CMD_A]), _override(cmd_b, command[i, CMD_B]))
    u[U_TQ_A] = torque_ring[0, slot]
    u[U_TQ_B] = torque_ring[1, slot]
    u[U_VALVE] = valve
    u[U_MOOG] = _override(moog, command[i, CMD_MOOG])
    u[U_BENCH_A] = _bench_opening(inputs.bench_a[i], setup.bench_supply[0], setup.bench_regulated[0], p_a, P)
    u[U_BENCH_B] = _bench_opening(inputs.bench_b[i], setup.bench_supply[1], setup.bench_regulated[1], p_b, P)
    u[U_BENCH_PS_A] = setup.bench_supply[0]
    u[U_BENCH_PS_B] = setup.bench_supply[1]
    sig[G_P_A], sig[G_P_B], sig[G_P_UP], sig[G_TEMP], sig[G_TURBINE] = p_a, p_b, p_up, temp, turbine
    sig[G_W_A], sig[G_W_B], sig[G_REF_A], sig[G_REF_B] = w_a, w_b, ra, rb
    sig[G_CMD_A], sig[G_CMD_B], sig[G_MOOG], sig[G_Q_ORIFICE] = cmd_a, cmd_b, moog, q_orifice
    sig[G_TQ_AMP_A], sig[G_TQ_AMP_B] = u[U_TQ_A], u[U_TQ_B]
    # 5. integrate to t_{k+1}
    ok = advance(x, u, P, loop.substep, timing.n_sub, dx, jac, aux, aux_scratch)
    # algebraic outputs at t_k with the inputs of step k (the first sub-step's)
    sig[G_PPORT_A], sig[G_PPORT_B] = aux[X_PPORT_A], aux[X_PPORT_B]
    sig[G_Q_A], sig[G_Q_B], sig[G_Q_MOOG] = aux[X_Q_A], aux[X_Q_B], aux[X_Q_MOOG]
    return ok


@njit(cache=True, inline="always", error_model="numpy")
def _record_state(row, t, x):
    """The trace row's plant-state part, at t_k before the step [SI]."""
    row[C_T] = t
    row[C_PHA], row[C_PHB] = x[P_A], x[P_B]
    row[C_WA], row[C_WB] = x[W_A], x[W_B]
    row[C_TA], row[C_TB] = x[TQ_A], x[TQ_B]
    row[C_S], row[C_PS] = x[SPOOL], x[P_GAL]


@njit(cache=True, inline="always", error_model="numpy")
def _record_signals(row, sig, modes, valve):
    """The trace row's measured, commanded and algebraic part (after the step) [SI]."""
    row[C_PA], row[C_PB] = sig[G_P_A], sig[G_P_B]
    row[C_WMA], row[C_WMB] = sig[G_W_A], sig[G_W_B]
    row[C_TCA], row[C_TCB] = sig[G_CMD_A], sig[G_CMD_B]
    ra, rb = sig[G_REF_A], sig[G_REF_B]
    row[C_RPA] = ra if modes[0] == MODE_PRESSURE else math.nan
    row[C_RPB] = rb if modes[1] == MODE_PRESSURE else math.nan
    row[C_RWA] = ra if modes[0] == MODE_SPEED else math.nan
    row[C_RWB] = rb if modes[1] == MODE_SPEED else math.nan
    row[C_U], row[C_PU] = valve, sig[G_P_UP]
    row[C_QO], row[C_QT] = sig[G_Q_ORIFICE], sig[G_TURBINE]
    row[C_M], row[C_TEMP] = sig[G_MOOG], sig[G_TEMP]
    row[C_TAA], row[C_TAB] = sig[G_TQ_AMP_A], sig[G_TQ_AMP_B]
    row[C_PTA], row[C_PTB] = sig[G_PPORT_A], sig[G_PPORT_B]
    row[C_QA], row[C_QB] = sig[G_Q_A], sig[G_Q_B]
    row[C_QS] = sig[G_Q_MOOG]


@njit(cache=True, error_model="numpy")
def run_steps(loop, inputs, k_start, state, out, env_out):
    """Run ``out.shape[0]`` controller steps from step ``k_start``, recording the trace.

    Parameters
    ----------
    loop : Loop
    inputs : StepInputs  row i drives step ``k_start + i``
    k_start : int  absolute number of the first step
    state : LoopState  updated in place
    out : float64[n, NCOL] trace rows; env_out : float64[n, MAX_SIGNALS] environment signals

    Returns
    -------
    int : -1 on success, else the step at which the state became non-finite.
    """
    work = new_work()
    dt = loop.timing.dt
    with_env = loop.setup.env_kind != 0
    for i in range(out.shape[0]):
        k = k_start + i
        row = out[i]
        _record_state(row, k * dt, state.x)
        ok = closed_loop_step(loop, inputs, i, k, state, work)
        _record_signals(row, work.signals, loop.setup.modes, inputs.valve[i])
        if with_env:
            for j in range(MAX_SIGNALS):
                env_out[i, j] = work.env_signals[j]
        if not ok:
            return k
    return -1
