"""The servo-valve rig's plant: the PVG valve under test, its pump, two port hoses, and per
port a flow meter in front of a servo-valve pair (supply valve in, tank valve out).

One dynamics signature, as :mod:`hilqual.rig.plant`: ``plant_rhs(x, u, P, S, dx, jac, aux)``
writes the state derivatives, the stiff diagonal of the pressure nodes and the algebraic
outputs; :func:`advance` integrates over one controller step with fixed sub-steps (linearly
implicit Euler on the pressure nodes, semi-implicit Euler on the spools).

Per port x in {A, B} (A = rod side, B = cap side, docs/CONTRACTS.md):

- port line: the PVG meter-in/meter-out edge in series with the hose line loss
  (:func:`hilqual.rig.plant._port_flow`, the motor rig's own function); the transducer sits
  at the PVG port;
- hose: ``(V/beta_eff(p)) p' = Q_valve - Q_servo - Q_relief``, the motor rig's hose, shock
  valve and cavitation floor (thesis p. 37, Fig. 48);
- flow meter and servo pair: ``Q_servo = Q_tank - Q_supply`` (> 0 absorbs from the port, as
  a motor's ``k_d w`` does) passes the meter's orifice and one land of its valve in series
  (:func:`hilqual.servovalve.physics.land_flow`; each land taken in series with the meter
  alone, exact while one land meters and the other only leaks); each spool second order;
  the supply valve is fed by the extra supply or, without it, the charge supply, and never
  passes oil back into it (a check valve).

Rig-wide: the PVG spool (PVES lag and rate limit), its compensators and open-centre bypass
(as :mod:`hilqual.rig.plant`), and the P gallery fed by the pump at the supply flow.  The oil
temperature is constant (the viscosity ratio is a parameter): this rig has no thermal model.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from hilqual.rig.physics import effective_bulk_modulus, smooth_positive, spool_opening
from hilqual.rig.plant import BYPASS_WIDTH_PA, RELIEF_WIDTH_PA, _compensator_rate, _port_flow
from hilqual.servovalve.physics import land_flow, meter_pressure_drop, spool_acceleration

__all__ = ["ServoParams", "plant_rhs", "advance", "NX", "NU", "NAUX", "STATE_NAMES"]

# --- state layout -------------------------------------------------------------------------
P_A, P_B, RC_A, RC_B, RM_A, RM_B, COMP_A, COMP_B, SPOOL, P_GAL = range(10)
XS_A, VS_A, XT_A, VT_A, XS_B, VS_B, XT_B, VT_B = range(10, 18)
NX = 18
STATE_NAMES = ("pressure_hose_a_pa", "pressure_hose_b_pa", "rc_a_pa", "rc_b_pa",
               "meter_drop_a_pa", "meter_drop_b_pa", "compensator_a_pa", "compensator_b_pa",
               "spool_pos", "supply_pressure_pa", "supply_valve_a", "supply_valve_rate_a_1_s",
               "tank_valve_a", "tank_valve_rate_a_1_s", "supply_valve_b",
               "supply_valve_rate_b_1_s", "tank_valve_b", "tank_valve_rate_b_1_s")
_IMPLICIT = (P_A, P_B, P_GAL)
_EXPLICIT = (RC_A, RC_B, RM_A, RM_B, COMP_A, COMP_B, SPOOL)

# --- inputs held over a controller step ---------------------------------------------------
U_VALVE, U_PUMP, U_S_A, U_T_A, U_S_B, U_T_B = range(6)
NU = 6

# --- algebraic outputs --------------------------------------------------------------------
X_Q_A, X_Q_B, X_PPORT_A, X_PPORT_B, X_QS_A, X_QS_B, X_BYPASS = range(7)
NAUX = 7


class ServoParams(NamedTuple):
    """The servo-valve rig's own plant values, flat and SI (built by
    :func:`hilqual.servovalve.simulate.servo_params`)."""

    flow_gain: float            # [m^3/(s*Pa^0.5)] K of one land
    leakage_gain: float         # [m^3/(s*Pa^0.5)] null leakage of one land
    natural_frequency: float    # [rad/s] servo spool
    damping: float              # [-]
    supply_pressure: float      # [Pa] feeding the supply valves (extra or charge supply)
    meter_coefficient: float    # [m^3/(s*Pa^0.5)] flow meter orifice
    viscosity_ratio: float      # [-] mu(T)/mu(T_ref) at the run's constant oil temperature


@njit(cache=True)
def _servo_pair(p, x_supply, x_tank, S, P):
    """Flow absorbed by a port's meter and servo pair [m^3/s] and its slope d/dp."""
    meter = 1.0 / (S.meter_coefficient * S.meter_coefficient)
    q_tank, s_tank = land_flow(x_tank, p, S.flow_gain, S.leakage_gain, P.transition_pressure,
                               meter)
    drop = S.supply_pressure - p
    q_supply, s_supply = 0.0, 0.0
    if drop > 0.0:  # check valve: never back into the supply
        q_supply, s_supply = land_flow(x_supply, drop, S.flow_gain, S.leakage_gain,
                                       P.transition_pressure, meter)
    return q_tank - q_supply, s_tank + s_supply


@njit(cache=True)
def _hose(x, ip, q_valve, s_valve, q_servo, s_servo, P, dx, jac):
    """Pressure rate of one port hose (the motor rig's hose, shock valve and floor)."""
    p = x[ip]
    over = p - P.relief_pressure
    q_relief = P.relief_gain * smooth_positive(over, RELIEF_WIDTH_PA)
    relief_slope = P.relief_gain * 0.5 * (1.0 + over / math.sqrt(over * over + RELIEF_WIDTH_PA ** 2))
    beta = effective_bulk_modulus(max(p + P.atmospheric, P.vapour_gauge + P.atmospheric),
                                  P.bulk_modulus, P.air_pressure)
    cap = P.hose_volume / beta
    rate = (q_valve - q_servo - q_relief) / cap
    if p <= P.vapour_gauge and rate < 0.0:
        rate = 0.0  # cavitation: the floor holds (Fig. 48)
    dx[ip] = rate
    jac[ip] = (s_valve - s_servo - relief_slope) / cap


@njit(cache=True)
def _port_pressure(p_hose, q, P, mu):
    """Pressure at the PVG port, where the transducer sits: hose plus line drop (p. 37)."""
    return p_hose + P.line_laminar * mu * q + P.line_turbulent * q * abs(q)


@njit(cache=True)
def _gallery(x, p_ls, q_meter_in, pump_flow, P, dx, jac):
    """P gallery fed by the pump; the open-centre bypass keeps it standby above the LS
    pressure (as :func:`hilqual.rig.plant.plant_rhs`).  Returns the bypass flow."""
    p_gal = x[P_GAL]
    over = p_gal - p_ls - P.standby
    q_bypass = P.bypass_gain * smooth_positive(over, BYPASS_WIDTH_PA)
    slope = P.bypass_gain * 0.5 * (1.0 + over / math.sqrt(over * over + BYPASS_WIDTH_PA ** 2))
    beta = effective_bulk_modulus(max(p_gal + P.atmospheric, P.vapour_gauge + P.atmospheric),
                                  P.bulk_modulus, P.air_pressure)
    dx[P_GAL] = beta / P.volume_gallery * (pump_flow - q_meter_in - q_bypass)
    jac[P_GAL] = -beta / P.volume_gallery * slope
    if p_gal <= P.vapour_gauge and dx[P_GAL] < 0.0:
        dx[P_GAL] = 0.0
    return q_bypass


@njit(cache=True)
def plant_rhs(x, u, P, S, dx, jac, aux):
    """Plant derivatives ``dx``, stiff diagonal ``jac`` and algebraic outputs ``aux``.

    Parameters
    ----------
    x : float64[NX]  state (STATE_NAMES; SI)
    u : float64[NU]  PVG command [V], pump flow [m^3/s], spool commands of the supply and
        tank valves of ports A and B [-]
    P : hilqual.rig.plant.PlantParams  the bench (PVG valve, hoses, oil, sensors)
    S : ServoParams
    """
    mu = S.viscosity_ratio
    for i in range(NX):
        jac[i] = 0.0
    spool, p_gal = x[SPOOL], x[P_GAL]
    opening = spool_opening(spool, P.overlap, P.opening_exponent)
    q_a, s_a, in_a = _port_flow(x[P_A], x[COMP_A], opening, spool > 0.0, P, mu)
    q_b, s_b, in_b = _port_flow(x[P_B], x[COMP_B], opening, spool < 0.0, P, mu)
    qs_a, ss_a = _servo_pair(x[P_A], x[XS_A], x[XT_A], S, P)
    qs_b, ss_b = _servo_pair(x[P_B], x[XS_B], x[XT_B], S, P)
    _hose(x, P_A, q_a, s_a, qs_a, ss_a, P, dx, jac)
    _hose(x, P_B, q_b, s_b, qs_b, ss_b, P, dx, jac)
    pport_a, pport_b = _port_pressure(x[P_A], q_a, P, mu), _port_pressure(x[P_B], q_b, P, mu)
    dx[COMP_A], _ = _compensator_rate(x[COMP_A], pport_a, p_gal, in_a and q_a > 0.0, P)
    dx[COMP_B], _ = _compensator_rate(x[COMP_B], pport_b, p_gal, in_b and q_b > 0.0, P)
    p_ls = pport_a if in_a else (pport_b if in_b else 0.0)
    q_meter_in = (q_a if in_a else 0.0) + (q_b if in_b else 0.0)
    aux[X_BYPASS] = _gallery(x, p_ls, q_meter_in, u[U_PUMP], P, dx, jac)
    # PVES spool: first-order position loop with a rate limit (hilqual.rig.plant)
    target = min(1.0, max(-1.0, (P.valve_neutral - u[U_VALVE]) / P.valve_offset))
    rate = (target - spool) / P.spool_time_constant
    dx[SPOOL] = min(P.spool_rate, max(-P.spool_rate, rate))
    for k in range(4):  # supply A, tank A, supply B, tank B: states and inputs in that order
        ix, iv = XS_A + 2 * k, VS_A + 2 * k
        dx[ix] = x[iv]
        dx[iv] = spool_acceleration(x[ix], x[iv], u[U_S_A + k], S.natural_frequency, S.damping)
    dx[RC_A] = P.rc_omega * (pport_a - x[RC_A])
    dx[RC_B] = P.rc_omega * (pport_b - x[RC_B])
    # the meter's differential transducer, through the same RC read-out as the ports
    dx[RM_A] = P.rc_omega * (meter_pressure_drop(qs_a, S.meter_coefficient) - x[RM_A])
    dx[RM_B] = P.rc_omega * (meter_pressure_drop(qs_b, S.meter_coefficient) - x[RM_B])
    aux[X_Q_A], aux[X_Q_B] = q_a, q_b
    aux[X_PPORT_A], aux[X_PPORT_B] = pport_a, pport_b
    aux[X_QS_A], aux[X_QS_B] = qs_a, qs_b


@njit(cache=True)
def advance(x, u, P, S, h, n_sub, dx, jac, aux, aux_scratch):
    """Integrate the plant over ``n_sub`` sub-steps of ``h`` [s] with ``u`` held.

    Pressures: linearly implicit Euler, floored at vapour pressure; spools: semi-implicit
    Euler (rate first), the servo spools stopped at their strokes (-1..1) and the PVG spool
    at its.  ``aux`` holds the algebraic outputs at the start of the step.  Returns False if
    the state became non-finite.
    """
    for j in range(n_sub):
        plant_rhs(x, u, P, S, dx, jac, aux if j == 0 else aux_scratch)
        for i in _IMPLICIT:
            x[i] = max(x[i] + h * dx[i] / (1.0 - h * jac[i]), P.vapour_gauge)
        for i in _EXPLICIT:
            x[i] += h * dx[i]
        for k in range(4):
            ix, iv = XS_A + 2 * k, VS_A + 2 * k
            x[iv] += h * dx[iv]
            x[ix] += h * x[iv]
            if abs(x[ix]) > 1.0:
                x[ix], x[iv] = math.copysign(1.0, x[ix]), 0.0
        if abs(x[SPOOL]) > 1.0:
            x[SPOOL] = math.copysign(1.0, x[SPOOL])
    return math.isfinite(np.sum(x))
