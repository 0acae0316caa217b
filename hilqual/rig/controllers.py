"""The rig's controllers at the 1 kHz controller rate (thesis ch. IV, Figs. 13, 20, 21, 32, 39).

Each controller is a compiled function of its parameters, its own state array (updated in
place) and the measured signals, returning its command.  Measured signals are what the real
controller saw: noisy, RC-filtered, quantised pressures; the amplifier's delayed digital
speed; the oil temperature reading.

- speed (Fig. 32): PID on speed error with a 50 Hz first-order derivative filter, the
  reference shifted by the pressure-based leakage compensation (Fig. 33), conditional
  integration at the torque limit (anti-windup);
- pressure, three designs: P1 PID only (Fig. 14), P2 lookup + D (Fig. 15), P3 lookup + P + D
  + low-speed compensation (Figs. 20, 21, 23); the error is filtered by a 40 Hz first-order
  Butterworth before the derivative (p. 35); optional pulse compensation (Fig. 31);
- supply flow (Fig. 39): lookup feed-forward on the Moog pressure drop + P on the orifice
  meter + I on the turbine meter, the orifice estimate corrected slowly toward the turbine.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = ["ControlParams", "Tables", "speed_control", "pressure_control", "flow_control",
           "lookup_torque", "MODE_OFF", "MODE_PRESSURE", "MODE_SPEED", "MODE_TORQUE",
           "DESIGN_P1", "DESIGN_P2", "DESIGN_P3", "NCS"]

MODE_OFF, MODE_PRESSURE, MODE_SPEED, MODE_TORQUE = 0, 1, 2, 3
DESIGN_P1, DESIGN_P2, DESIGN_P3 = 1, 2, 3

# per-port controller state layout
CS_INTEGRAL, CS_ERR_PREV, CS_DERIV, CS_ERR_FILT, CS_PULSE_LEFT, CS_P_FILT, CS_ERR_IN_PREV, CS_P_IN_PREV = (
    0, 1, 2, 3, 4, 5, 6, 7)
NCS = 8
# flow controller state layout
FS_INTEGRAL, FS_CORRECTION = 0, 1


class ControlParams(NamedTuple):
    """Controller gains and filter constants (SI), as the compiled code reads them."""

    dt: float
    torque_limit: float
    speed_kp: float
    speed_ki: float
    speed_kd: float
    speed_deriv_alpha: float  # exp(-2 pi f_c dt) of the 50 Hz derivative filter
    leakage_compensation: float
    p1_kp: float
    p1_ki: float
    p1_kd: float
    p2_kd: float
    p3_kp: float
    p3_kd: float
    pressure_filter_pole: float  # (1 - K) / (1 + K), K = tan(pi 40 Hz dt): the bilinear 40 Hz Butterworth
    low_speed_threshold: float
    pulse_threshold: float
    pulse_torque: float
    pulse_steps: float
    flow_kp: float
    flow_ki: float
    orifice_correction_rate: float
    source_pressure: float
    transition_pressure: float


class Tables(NamedTuple):
    """Calibrated lookup tables (thesis Figs. 19-21, 33 and the Moog table of p. 59)."""

    pressure_grid: np.ndarray  # [Pa], ascending
    speed_grid: np.ndarray  # [rad/s], ascending
    temperature_grid: np.ndarray  # [degC], ascending
    torque: np.ndarray  # [nT, nW, nP] steady torque [N*m] for (T, w, p)
    floor_pressure: np.ndarray  # [nW] lowest desired pressure held at speed w [Pa] (line loss)
    low_speed_adjustment: np.ndarray  # [nP] desired-pressure adjustment at low speed [Pa]
    bench_torque: np.ndarray  # [nP] the second design's table: steady torque on the Fig. 12 bench [N*m]
    leakage_speed_per_pa: float  # speed that holds pressure at zero flow, per Pa [rad/(s*Pa)]
    moog_gain: float  # calibrated Q / (x sqrt(dp)) [m^3/(s*Pa^0.5)]
    orifice_coefficient: float  # calibrated Q / sqrt(dp) of the orifice meter


@njit(cache=True, inline="always", error_model="numpy")
def _interval(grid, value):
    """Index i and weight w so that value ~ grid[i]*(1-w) + grid[i+1]*w (clamped)."""
    n = grid.shape[0]
    if n == 1 or value <= grid[0]:
        return 0, 0.0
    if value >= grid[n - 1]:
        return n - 2, 1.0
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if grid[mid] <= value:
            lo = mid
        else:
            hi = mid
    return lo, (value - grid[lo]) / (grid[lo + 1] - grid[lo])


@njit(cache=True, inline="always", error_model="numpy")
def _highest_holding_speed(speed_grid, floor_pressure, pressure):
    """The highest absorbing speed [rad/s] at which ``pressure`` [Pa] was held in calibration.

    Above a speed the line loss between transducer and motor alone exceeds a low desired
    pressure (p. 44); the map there is an extrapolation the rig never produced.  Reading it
    at the measured speed would command ever more driving torque as the motor speeds up, a
    runaway once the hose cavitates and stops resisting; the look-up reads the map at this
    speed instead.  ``floor_pressure`` is interpolated linearly between grid speeds.
    """
    previous_speed, previous_floor = 0.0, 0.0  # at standstill every pressure holds
    for k in range(speed_grid.size):
        if speed_grid[k] <= 0.0:
            continue
        if floor_pressure[k] > pressure:
            if floor_pressure[k] <= previous_floor:
                return previous_speed
            share = max(pressure - previous_floor, 0.0) / (floor_pressure[k] - previous_floor)
            return previous_speed + share * (speed_grid[k] - previous_speed)
        previous_speed, previous_floor = speed_grid[k], floor_pressure[k]
    return np.inf


@njit(cache=True, inline="always", error_model="numpy")
def lookup_torque(tables, pressure, speed, temperature):
    """Steady-state torque for (desired pressure [Pa], speed [rad/s], temperature [degC]).

    Trilinear interpolation in the calibrated map, clamped at its edges (Fig. 20: "a linear
    interpolated map between desired pressure and torque, to which an adjustment based on
    temperature and flow rate is added").  Desired pressures below the lowest calibrated one
    (gauge zero) are held at it: a hose cannot be asked below atmospheric by feed-forward.
    The speed is held at the highest one that showed the desired pressure in calibration
    (:func:`_highest_holding_speed`).
    """
    pg = tables.pressure_grid
    pressure = max(pressure, pg[0])  # no feed-forward below the lowest calibrated pressure
    speed = min(speed, _highest_holding_speed(tables.speed_grid, tables.floor_pressure, pressure))
    ip, wp = _interval(pg, pressure)
    iw, ww = _interval(tables.speed_grid, speed)
    it, wt = _interval(tables.temperature_grid, temperature)
    t = tables.torque
    total = 0.0
    for a, fa in ((it, 1.0 - wt), (min(it + 1, t.shape[0] - 1), wt)):
        for b, fb in ((iw, 1.0 - ww), (iw + 1, ww)):
            row = t[a, b]
            total += fa * fb * (row[ip] * (1.0 - wp) + row[ip + 1] * wp)
    return total


@njit(cache=True, inline="always", error_model="numpy")
def _pressure_row(tables, row, pressure):
    """A table row over the pressure grid [nP] read at ``pressure`` [Pa] (linear, clamped)."""
    ip, wp = _interval(tables.pressure_grid, pressure)
    return row[ip] * (1.0 - wp) + row[ip + 1] * wp


@njit(cache=True, inline="always", error_model="numpy")
def _butterworth(pole, y_prev, x, x_prev):
    """One step of a first-order Butterworth low-pass by the bilinear transform [unit of x].

    ``y_k = pole y_(k-1) + (1 - pole)/2 (x_k + x_(k-1))``: what MATLAB's ``butter(1, Wn)``
    (bilinear, prewarped) gives for the thesis's "40Hz first order Butterworth lowpass filter"
    (p. 35); its zero at the Nyquist frequency takes out the samples' alternating part.
    """
    return pole * y_prev + 0.5 * (1.0 - pole) * (x + x_prev)


@njit(cache=True, inline="always", error_model="numpy")
def _clip(value, limit):
    return min(limit, max(-limit, value))


@njit(cache=True, inline="always", error_model="numpy")
def speed_control(C, tables, cs, speed_ref, speed_meas, pressure_meas):
    """Speed PID with leakage compensation and anti-windup (Fig. 32) -> torque [N*m].

    Parameters
    ----------
    speed_ref, speed_meas : float  [rad/s]
    pressure_meas : float  [Pa] port pressure, for the leakage compensation (Fig. 33)
    """
    # Fig. 33: speed that holds pressure at zero flow; adding it makes net flow = k_d * w_ref
    ref = speed_ref + C.leakage_compensation * tables.leakage_speed_per_pa * max(pressure_meas, 0.0)
    err = ref - speed_meas
    deriv = C.speed_deriv_alpha * cs[CS_DERIV] + (1.0 - C.speed_deriv_alpha) * (err - cs[CS_ERR_PREV]) / C.dt
    cs[CS_DERIV] = deriv
    cs[CS_ERR_PREV] = err
    unsat = C.speed_kp * err + C.speed_ki * cs[CS_INTEGRAL] + C.speed_kd * deriv
    # conditional integration: do not integrate further into saturation
    if abs(unsat) < C.torque_limit or unsat * err < 0.0:
        cs[CS_INTEGRAL] += err * C.dt
    # the PID output accelerates the shaft (w > 0 absorbs oil); a positive electric torque
    # pressurises the port and decelerates it, hence the sign
    return -_clip(unsat, C.torque_limit)


@njit(cache=True, inline="always", error_model="numpy")
def pressure_control(C, tables, cs, design, pulse_on, pressure_ref, pressure_meas, speed_meas, temperature):
    """Pressure controller of design P1, P2 or P3 (Figs. 13-15, 20-23) -> torque [N*m].

    Parameters
    ----------
    design : int  DESIGN_P1 | DESIGN_P2 | DESIGN_P3
    pulse_on : bool  pulse compensation for gear-tooth spikes (Fig. 31)
    pressure_ref, pressure_meas : float  [Pa]
    speed_meas : float  [rad/s]
    temperature : float  [degC]
    """
    ref = pressure_ref
    if design == DESIGN_P3 and abs(speed_meas) < C.low_speed_threshold:
        ref = pressure_ref + _pressure_row(tables, tables.low_speed_adjustment, pressure_ref)  # Fig. 21
    err = ref - pressure_meas
    filt = _butterworth(C.pressure_filter_pole, cs[CS_ERR_FILT], err, cs[CS_ERR_IN_PREV])  # p. 35
    deriv = (filt - cs[CS_ERR_FILT]) / C.dt
    cs[CS_ERR_FILT] = filt
    cs[CS_ERR_IN_PREV] = err
    if design == DESIGN_P1:
        cs[CS_INTEGRAL] += err * C.dt
        torque = C.p1_kp * err + C.p1_ki * cs[CS_INTEGRAL] + C.p1_kd * deriv
        if abs(torque) > C.torque_limit and torque * err > 0.0:
            cs[CS_INTEGRAL] -= err * C.dt  # anti-windup
    elif design == DESIGN_P2:
        # the second design's table was pressure -> torque only (p. 32, "mostly linear"), made
        # on the Fig. 12 bench; the flow and temperature corrections came with the final circuit (p. 37)
        torque = _pressure_row(tables, tables.bench_torque, ref) + C.p2_kd * deriv
    else:
        torque = lookup_torque(tables, ref, speed_meas, temperature) + C.p3_kp * err + C.p3_kd * deriv
    # pulse compensation: a negative torque pulse when the pressure rises faster than a spike
    # threshold (Fig. 31); the filtered measured pressure's rate is the trigger
    pf = _butterworth(C.pressure_filter_pole, cs[CS_P_FILT], pressure_meas, cs[CS_P_IN_PREV])
    rate = (pf - cs[CS_P_FILT]) / C.dt
    cs[CS_P_FILT] = pf
    cs[CS_P_IN_PREV] = pressure_meas
    if pulse_on:
        if cs[CS_PULSE_LEFT] <= 0.0 and rate > C.pulse_threshold:
            cs[CS_PULSE_LEFT] = C.pulse_steps
        if cs[CS_PULSE_LEFT] > 0.0:
            torque -= C.pulse_torque
            cs[CS_PULSE_LEFT] -= 1.0
    return _clip(torque, C.torque_limit)


@njit(cache=True, inline="always", error_model="numpy")
def flow_control(C, tables, fs, flow_ref, p_upstream_meas, p_gallery_meas, turbine_meas):
    """Supply flow regulation with the Moog valve (Fig. 39) -> Moog command [-1..1].

    Returns (command, orifice-meter flow estimate [m^3/s]).
    """
    dp_orifice = p_upstream_meas - p_gallery_meas
    s = dp_orifice * dp_orifice + C.transition_pressure * C.transition_pressure
    q_orifice = tables.orifice_coefficient * dp_orifice / math.sqrt(math.sqrt(s)) + fs[FS_CORRECTION]
    # p. 62: the orifice prediction adjusts slowly toward the turbine meter
    fs[FS_CORRECTION] += C.orifice_correction_rate * (turbine_meas - q_orifice) * C.dt
    fs[FS_INTEGRAL] += (flow_ref - turbine_meas) * C.dt
    dp_moog = max(C.source_pressure - p_upstream_meas, 1e5)
    feedforward = flow_ref / (tables.moog_gain * math.sqrt(dp_moog))
    command = feedforward + C.flow_kp * (flow_ref - q_orifice) + C.flow_ki * fs[FS_INTEGRAL]
    return min(1.0, max(-1.0, command)), q_orifice
