"""The servo-valve rig's fixed-step engine: sensors, environment and controllers at 1 ms, the
plant in sub-steps (as :mod:`hilqual.rig.engine`).

Per controller step k:

1. the port transducers read the plant (RC filter + noise, clipped at full scale, quantised:
   the motor rig's transducers); each flow meter reads its differential transducer (RC
   filter, zero offset, noise) and reports ``k sign(dp) sqrt|dp|``;
2. the environment steps on the measured signals (its "motor speeds" are the metered port
   flows over ``k_d``: the flow a motor would have absorbed) and writes port references;
3. each port's controller gives a flow demand and the valve pair its spool commands, which
   the servo-valve amplifiers apply at once (analogue current drive: no 4 ms clock);
4. a supply valve asked to meter more than it can pass at its true drop counts toward
   "starved": a stretch of ``starved_steps`` in a row is recorded (the run is then not
   emulated);
5. the trace row is written and the plant integrated to t_{k+1} with the commands held.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hilqual.environments.dispatch import MAX_SIGNALS, environment_step
from hilqual.rig.sensors import quantize
from hilqual.servovalve.controllers import MODE_FLOW, MODE_PRESSURE, pressure_demand, valve_commands
from hilqual.servovalve.physics import metered_flow
from hilqual.servovalve.plant import (
    NAUX, NU, NX, P_A, P_GAL, RC_A, RM_A, SPOOL, U_PUMP, U_S_A, U_VALVE,
    X_PPORT_A, X_PPORT_B, X_Q_A, X_Q_B, X_QS_A, X_QS_B, advance,
)

__all__ = ["TRACE_COLUMNS", "run_compiled", "MAX_SIGNALS"]

#: Trace columns, in order (docs/CONTRACTS.md where they apply; the servo rig's own flows
#: ``ref_flow_x_m3_s``, ``flow_meas_x_m3_s``, ``flow_servo_x_m3_s``, ``flow_demand_x_m3_s``).
TRACE_COLUMNS = (
    "time_s",
    "pressure_a_pa", "pressure_b_pa", "pressure_true_a_pa", "pressure_true_b_pa",
    "pressure_hose_a_pa", "pressure_hose_b_pa", "ref_pressure_a_pa", "ref_pressure_b_pa",
    "ref_flow_a_m3_s", "ref_flow_b_m3_s", "flow_a_m3_s", "flow_b_m3_s",
    "flow_meas_a_m3_s", "flow_meas_b_m3_s", "flow_servo_a_m3_s", "flow_servo_b_m3_s",
    "flow_demand_a_m3_s", "flow_demand_b_m3_s", "valve_cmd_v", "spool_pos", "supply_pressure_pa",
)
NCOL = len(TRACE_COLUMNS)
C_PA, C_PTA, C_PHA, C_RPA, C_RQA, C_QA, C_QMA, C_QSA, C_QDA = 1, 3, 5, 7, 9, 11, 13, 15, 17
C_U, C_S, C_PS = 19, 20, 21


@njit(cache=True)
def _read_pressure(filtered, noise, full_scale, quantum):
    """Transducer read-out: range 0..full scale, then the A/D quantum [Pa] (as the motor
    rig's, hilqual.rig.engine)."""
    return quantize(min(max(filtered + noise, 0.0), full_scale), quantum)


@njit(cache=True)
def _demand(mode, cs, ref, p_meas, q_meas, C):
    """A port's flow demand [m^3/s] and the reference it was given ([Pa], or [m^3/s] for
    a flow port)."""
    if mode == MODE_PRESSURE:
        return pressure_demand(cs, ref, p_meas, q_meas, C), ref
    if mode == MODE_FLOW:
        flow = C.displacement * ref  # the catalogue's speed reference as a flow
        return flow, flow
    return 0.0, 0.0


@njit(cache=True)
def _starve(count, starved, port, k, from_supply, hose_pressure, S, C, limit):
    """Count the steps in a row a port's supply valve is asked to meter flow it cannot: more
    than its fully open land passes at the true drop, or any flow with less than the
    minimum drop left (the port at its supply's pressure); record the first long stretch's
    start step and the longest stretch [steps] in ``starved[port]``.

    A diagnosis of the simulator from the plant's state, not the controller's (noisy) view.
    """
    drop = S.supply_pressure - hose_pressure
    capacity = S.flow_gain * math.sqrt(max(drop, 0.0))
    short = from_supply > 0.0 and (drop < C.minimum_drop or from_supply >= capacity)
    count[port] = count[port] + 1 if short else 0
    if count[port] >= limit and starved[port, 0] < 0:
        starved[port, 0] = k - count[port] + 1
    starved[port, 1] = max(starved[port, 1], count[port])


@njit(cache=True)
def _record(row, k, dt, x, p, q_meas, ref, demand, modes, valve):
    """The row of step k from the state at t_k (before the plant advances)."""
    row[0] = k * dt
    for j in range(2):
        row[C_PA + j], row[C_PHA + j], row[C_QMA + j], row[C_QDA + j] = p[j], x[P_A + j], q_meas[j], demand[j]
        row[C_RPA + j] = ref[j] if modes[j] == MODE_PRESSURE else math.nan
        row[C_RQA + j] = ref[j] if modes[j] == MODE_FLOW else math.nan
    row[C_U], row[C_S], row[C_PS] = valve, x[SPOOL], x[P_GAL]


@njit(cache=True)
def _record_flows(row, aux):
    """The algebraic outputs at t_k with the inputs of step k (the first sub-step's)."""
    row[C_PTA], row[C_PTA + 1] = aux[X_PPORT_A], aux[X_PPORT_B]
    row[C_QA], row[C_QA + 1] = aux[X_Q_A], aux[X_Q_B]
    row[C_QSA], row[C_QSA + 1] = aux[X_QS_A], aux[X_QS_B]


@njit(cache=True)
def run_compiled(P, S, C, x, n_sub, sensor, meter, modes, env_ref, ref_a, ref_b, valve, pump,
                 noise, meter_noise, starved_steps, env_kind, env_params, env_state, out,
                 env_out, starved):
    """Run the servo-valve rig for ``out.shape[0]`` controller steps.

    Parameters
    ----------
    P : hilqual.rig.plant.PlantParams (the bench; its line includes the meter orifice)
    S : ServoParams; C : ServoControl
    x : float64[NX]  initial plant state (updated)
    n_sub : int  plant sub-steps per controller step
    sensor : float64[2]  pressure full scale [Pa], A/D quantum [Pa]
    meter : float64[3]  meter coefficient [m^3/(s*Pa^0.5)], zero offset [Pa], transition [Pa]
    modes : int64[2]  MODE_OFF / MODE_PRESSURE / MODE_FLOW of ports A, B
    env_ref : bool[2]  whether a port's reference comes from the environment
    ref_a, ref_b : float64[n]  [Pa] or [rad/s] by mode; valve : [V]; pump : [m^3/s]
    noise, meter_noise : float64[2, n]  transducer noise of the ports and meters [Pa]
    starved_steps : int  supply saturation in a row that makes the run not emulated
    env_kind : int; env_params, env_state : float64[:]
    out : float64[n, NCOL]; env_out : float64[n, MAX_SIGNALS]
    starved : int64[2, 2]  per port: first starved step (-1: none), longest stretch [steps]

    Returns
    -------
    int : -1 on success, else the step at which the state became non-finite.
    """
    dt = C.dt
    h = dt / n_sub
    cs = np.zeros((2, 3))
    u, dx, jac = np.zeros(NU), np.zeros(NX), np.zeros(NX)
    aux, aux_scratch = np.zeros(NAUX), np.zeros(NAUX)
    measured, env_sig = np.zeros(5), np.zeros(MAX_SIGNALS)
    p, q_meas, ref, demand = np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2)
    count = np.zeros(2, dtype=np.int64)
    for k in range(out.shape[0]):
        for j in range(2):  # 1. sensors
            p[j] = _read_pressure(x[RC_A + j], noise[j, k], sensor[0], sensor[1])
            q_meas[j] = metered_flow(x[RM_A + j] + meter[1] + meter_noise[j, k], meter[0], meter[2])
        ref[0], ref[1] = ref_a[k], ref_b[k]
        if env_kind != 0:  # 2. environment
            measured[0], measured[1] = p[0], p[1]
            measured[2], measured[3] = q_meas[0] / C.displacement, q_meas[1] / C.displacement
            measured[4] = valve[k]
            environment_step(env_kind, env_params, env_state, measured, env_sig, dt)
            env_out[k, :] = env_sig
            for j in range(2):
                if env_ref[j]:
                    ref[j] = env_sig[j]
        for j in range(2):  # 3.-4. controllers, valve pair, supply starvation
            demand[j], ref[j] = _demand(modes[j], cs[j], ref[j], p[j], q_meas[j], C)
            supply, tank, from_supply = valve_commands(demand[j], p[j], q_meas[j], C)
            u[U_S_A + 2 * j], u[U_S_A + 2 * j + 1] = supply, tank
            _starve(count, starved, j, k, from_supply, x[P_A + j], S, C, starved_steps)
        u[U_VALVE], u[U_PUMP] = valve[k], pump[k]
        _record(out[k], k, dt, x, p, q_meas, ref, demand, modes, valve[k])  # 5.
        ok = advance(x, u, P, S, h, n_sub, dx, jac, aux, aux_scratch)
        _record_flows(out[k], aux)
        if not ok:
            return k
    return -1
