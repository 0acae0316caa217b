"""The plant: two motor units, their hoses, the valve under test and the regulated supply.

One dynamics signature (python-control ``nlsys`` style):
``plant_rhs(x, u, P, dx, jac, aux)`` writes the time derivatives of the state ``x`` for the
held inputs ``u``, the Jacobian entries the integrator needs (the stiff pressure nodes'
diagonal, the shafts' coupling to hose and torque), and algebraic outputs (flows, port
pressures, heat).  :func:`hilqual.rig.integrator.advance` steps it in fixed sub-steps; the
numerical-honesty tests integrate the same ``plant_rhs`` with ``scipy.integrate.solve_ivp``.

Physics (thesis ch. IV-V):

- motor unit x in {A, B}: ``J w' = k_d f(theta) p - tau - b w - friction`` (torque of the
  gear unit on the port pressure, electric torque, viscous and Karnopp Coulomb/static
  friction); ``theta' = w``; ``tau' = (tau_amp - tau)/T_i`` (current loop);
- hose: ``(V/beta_eff(p)) p' = Q_valve - k_d f(theta) w - c_leak g(theta) p / mu_ratio - Q_relief``;
  at the vapour floor the oil column parts: the volume drawn out of the hose becomes a vapour
  void ``V_void' = -Q_net`` and the pressure stays at the floor until the void has refilled
  (:func:`hose_rates`);
- sensor at the valve port: ``p_port = p + R(T) Q + K Q|Q|`` (line loss, p. 37);
- valve: PVES spool (lag + rate limit), pressure-compensated meter-in, meter-out orifice to
  tank, open-centre bypass with load sensing, shock valves, anti-cavitation from tank;
- supply: constant-pressure source -> Moog valve (2nd-order spool) -> orifice meter ->
  P gallery; turbine meter lag; lumped oil temperature heated by throttling.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from hilqual.rig.params import RigParameters
from hilqual.rig.physics import (
    displacement_factor,
    bulk_modulus_slope,
    effective_bulk_modulus,
    friction_levels,
    leakage_factor,
    moog_flow,
    regularized_orifice_flow,
    series_restriction_flow,
    smooth_positive,
    spool_opening,
    viscosity_ratio,
)

__all__ = ["PlantParams", "plant_params", "plant_rhs", "initial_state", "hose_rates",
           "STATE_NAMES", "AUX_NAMES", "NX", "NU", "NAUX", "NJ", "PRESSURE_STATES", "VOID_STATES"]

# --- state layout -------------------------------------------------------------------------
W_A, TH_A, P_A, TQ_A, W_B, TH_B, P_B, TQ_B = 0, 1, 2, 3, 4, 5, 6, 7
SPOOL, MOOG_X, MOOG_V, P_UP, P_GAL, Q_TURB, TEMP = 8, 9, 10, 11, 12, 13, 14
RC_A, RC_B, RC_UP, RC_GAL = 15, 16, 17, 18
COMP_A, COMP_B = 19, 20
VOID_A, VOID_B = 21, 22
NX = 23
STATE_NAMES = (
    "speed_a_rad_s", "angle_a_rad", "pressure_hose_a_pa", "torque_a_nm",
    "speed_b_rad_s", "angle_b_rad", "pressure_hose_b_pa", "torque_b_nm",
    "spool_pos", "moog_spool", "moog_spool_rate_1_s", "pressure_upstream_pa", "supply_pressure_pa",
    "flow_turbine_true_m3_s", "oil_temp_c", "rc_a_pa", "rc_b_pa", "rc_upstream_pa", "rc_gallery_pa",
    "compensator_a_pa", "compensator_b_pa", "void_volume_a_m3", "void_volume_b_m3",
)
PRESSURE_STATES = (P_A, P_B, P_UP, P_GAL)
VOID_STATES = (VOID_A, VOID_B)

# --- Jacobian entries the integrator uses (``jac``, float64[NJ]): jac[i] of a pressure state
# i is dp_i'/dp_i; then, per port, the couplings of its shaft, hose and compensator chamber
# (0 where they vanish: a stuck shaft, a parted column, a compensator not metering)
J_WP_A, J_WP_B = NX, NX + 1  # dw'/dp of the hose
J_WT_A, J_WT_B = NX + 2, NX + 3  # dw'/dtau of the electric torque
J_PC_A, J_PC_B = NX + 4, NX + 5  # dp'/dp_comp: the meter-in flow's dependence on the chamber
J_CP_A, J_CP_B = NX + 6, NX + 7  # dp_comp'/dp: the compensator following the port pressure
J_PW_A, J_PW_B = NX + 8, NX + 9  # dp'/dw: the motor's displacement flow out of the hose
J_VW_A, J_VW_B = NX + 10, NX + 11  # dV_void'/dw: the same flow into a parted column's void
NJ = NX + 12

# --- inputs held over a controller step ---------------------------------------------------
U_TQ_A, U_TQ_B, U_VALVE, U_MOOG, U_BENCH_A, U_BENCH_B = 0, 1, 2, 3, 4, 5
U_BENCH_PS_A, U_BENCH_PS_B = 6, 7
NU = 8

# --- algebraic outputs --------------------------------------------------------------------
X_Q_A, X_Q_B, X_PPORT_A, X_PPORT_B, X_Q_MOOG, X_Q_ORIF, X_Q_BYPASS, X_HEAT = 0, 1, 2, 3, 4, 5, 6, 7
X_DRIVE_A, X_DRIVE_B, X_STATIC_A, X_STATIC_B = 8, 9, 10, 11
NAUX = 12
AUX_NAMES = ("flow_a_m3_s", "flow_b_m3_s", "pressure_true_a_pa", "pressure_true_b_pa",
             "supply_flow_m3_s", "flow_orifice_true_m3_s", "bypass_flow_m3_s", "heat_w",
             "drive_torque_a_nm", "drive_torque_b_nm", "static_friction_a_nm", "static_friction_b_nm")

STICK_RELAX_S = 1e-3  # [s] decay of the residual speed once stuck (Karnopp, numerical)
LAMINAR_FLOOR_SHARE = 1e-3  # [1] of the orifice's laminar resistance sqrt(dp_t)/k
RELIEF_WIDTH_PA = 1e5  # [Pa] rounding of the shock-valve cracking edge
BYPASS_WIDTH_PA = 2e4  # [Pa] rounding of the open-centre bypass edge


class PlantParams(NamedTuple):
    """Plant parameters, flat and SI, as the compiled code reads them (built from a rig)."""

    inertia: float
    displacement: float
    tooth_count: float
    displacement_ripple: float
    leakage: float
    leakage_ripple: float
    leakage_sharpness: float
    once_per_rev_leakage: float
    coulomb: float
    pressure_friction: float
    breakaway: float
    stribeck: float
    viscous: float
    stick_speed: float
    torque_time_constant: float
    torque_limit: float
    hose_volume: float
    bulk_modulus: float
    air_pressure: float
    line_laminar: float
    line_turbulent: float
    reference_temperature: float
    viscosity_coefficient: float
    vapour_gauge: float
    atmospheric: float
    valve_neutral: float
    valve_offset: float
    overlap: float
    opening_exponent: float
    spool_time_constant: float
    spool_rate: float
    meter_in_coefficient: float
    compensator_pressure: float
    compensator_time_constant: float
    meter_out_coefficient: float
    standby: float
    bypass_gain: float
    relief_pressure: float
    relief_gain: float
    transition_pressure: float
    source_pressure: float
    moog_gain: float
    moog_wn: float
    moog_zeta: float
    volume_upstream: float
    volume_gallery: float
    orifice_coefficient: float
    turbine_time_constant: float
    heat_capacity: float
    cooling: float
    ambient: float
    rc_omega: float


def plant_params(rig: RigParameters) -> PlantParams:
    """Derive the compiled plant's parameters from a validated rig (SI)."""
    v = rig.values
    gm, hose, oil, valve, sup = v["gear_motor"], v["hose"], v["oil"], v["valve"], v["supply"]
    inertia = v["motor"]["rotor_inertia"] + v["motor"]["coupling_inertia"] + gm["inertia"]
    return PlantParams(
        inertia=inertia,
        displacement=gm["displacement"],
        tooth_count=gm["tooth_count"],
        displacement_ripple=gm["displacement_ripple"],
        leakage=gm["leakage_coefficient"],
        leakage_ripple=gm["leakage_ripple"],
        leakage_sharpness=gm["leakage_ripple_sharpness"],
        once_per_rev_leakage=gm["once_per_rev_leakage"],
        coulomb=gm["coulomb_torque"],
        pressure_friction=gm["pressure_friction"],
        breakaway=gm["breakaway_ratio"],
        stribeck=gm["stribeck_speed"],
        viscous=gm["viscous_friction"],
        stick_speed=gm["stick_speed"],
        torque_time_constant=v["amplifier"]["torque_time_constant"],
        torque_limit=v["amplifier"]["torque_limit"],
        hose_volume=hose["volume"],
        bulk_modulus=hose["bulk_modulus"],
        air_pressure=hose["air_pressure"],
        line_laminar=hose["line_laminar_resistance"],
        line_turbulent=hose["line_turbulent_coefficient"],
        reference_temperature=oil["reference_temperature"],
        viscosity_coefficient=oil["viscosity_temperature_coefficient"],
        vapour_gauge=oil["vapour_pressure"] - oil["atmospheric_pressure"],
        atmospheric=oil["atmospheric_pressure"],
        valve_neutral=valve["neutral_command"],
        valve_offset=valve["full_command_offset"],
        overlap=valve["deadband"] / valve["full_command_offset"],
        opening_exponent=valve["opening_exponent"],
        spool_time_constant=valve["spool_time_constant"],
        spool_rate=1.0 / valve["full_stroke_time"],
        meter_in_coefficient=valve["nominal_flow"] / math.sqrt(valve["compensator_pressure"]),
        compensator_pressure=valve["compensator_pressure"],
        compensator_time_constant=valve["compensator_time_constant"],
        meter_out_coefficient=valve["nominal_flow"] / math.sqrt(valve["meter_out_pressure_drop"]),
        standby=valve["standby_pressure"],
        bypass_gain=valve["bypass_gain"],
        relief_pressure=valve["port_relief_pressure"],
        relief_gain=valve["relief_gain"],
        transition_pressure=valve["transition_pressure"],
        source_pressure=sup["source_pressure"],
        moog_gain=sup["moog_rated_flow"] / math.sqrt(sup["moog_rated_pressure_drop"]),
        moog_wn=2.0 * math.pi * sup["moog_natural_frequency"],
        moog_zeta=sup["moog_damping"],
        volume_upstream=sup["volume_upstream"],
        volume_gallery=sup["volume_gallery"],
        orifice_coefficient=sup["flow_reference"] / math.sqrt(sup["orifice_pressure_drop"]),
        turbine_time_constant=sup["turbine_time_constant"],
        heat_capacity=v["thermal"]["heat_capacity"],
        cooling=v["thermal"]["cooling_conductance"],
        ambient=v["thermal"]["ambient_temperature"],
        rc_omega=2.0 * math.pi * v["sensors"]["rc_cutoff"],
    )


def initial_state(rig: RigParameters, temperature_c: float | None = None) -> np.ndarray:
    """Plant state at rest: pressures at gauge zero except the supply at standby."""
    x = np.zeros(NX)
    x[TH_A] = x[TH_B] = rig["gear_motor.initial_angle"]
    x[TEMP] = rig["thermal.initial_temperature"] if temperature_c is None else temperature_c
    return x


@njit(cache=True, inline="always", error_model="numpy")
def _port_flow(p_hose, p_comp, opening, toward_this_port, P, mu):
    """Valve -> port flow [m^3/s], its slope d/d(p_hose), and whether it is meter-in, at the
    metering edges' ``opening`` [0..1] (:func:`~hilqual.rig.physics.spool_opening`).

    Meter-in (spool toward this port): the metering edge passes oil from the compensator's
    intermediate chamber (pressure ``p_comp``, a state) through the line to the hose; never
    back into P (the compensator is a check valve).  Meter-out: orifice and line to tank
    (anti-cavitation from tank when the hose is below gauge zero).
    """
    if opening <= 0.0:
        return 0.0, 0.0, False
    k = (P.meter_in_coefficient if toward_this_port else P.meter_out_coefficient) * opening
    # the laminar line loss keeps the slope finite at dp = 0; a small fraction of the orifice's
    # own laminar resistance is a floor for a rig file without line losses
    line_r = P.line_laminar * mu + LAMINAR_FLOOR_SHARE * math.sqrt(P.transition_pressure) / k
    if toward_this_port:
        q, slope = series_restriction_flow(p_comp - p_hose, k, line_r, P.line_turbulent)
        if q <= 0.0:
            return 0.0, 0.0, True
        return q, -slope, True
    q, slope = series_restriction_flow(p_hose, k, line_r, P.line_turbulent)
    return -q, -slope, False


@njit(cache=True, inline="always", error_model="numpy")
def _bench_source(p_hose, value, supply_pressure, P):
    """Flow of the calibration bench into a port [m^3/s] and its slope d/d(p_hose).

    ``supply_pressure <= 0``: an ideal flow source of ``value`` [m^3/s].  Otherwise a valve at a
    fixed opening from a constant-pressure supply straight into the motor (the Moog valve of
    thesis Fig. 12, its transducer at the motor): ``value`` is its orifice coefficient
    [m^3/(s*Pa^0.5)].
    """
    if supply_pressure <= 0.0:
        return value, 0.0
    q, slope = regularized_orifice_flow(supply_pressure - p_hose, value, P.transition_pressure)
    return q, -slope


@njit(cache=True, inline="always", error_model="numpy")
def _compensator_rate(p_comp, p_port, p_gallery, metering, P):
    """Rate of the compensator's intermediate pressure [Pa/s] (PVB section compensator) and
    its coupling to the port pressure d(rate)/d(p_port) [1/s].

    The compensator spool holds the metering edge's drop at ``compensator_pressure`` with a
    first-order lag; it cannot raise the chamber above the P gallery (then it is wide open),
    and with the edge closed it opens fully.  Its lag is the valve's "hydro-mechanical flow
    regulator" (thesis pp. 42, 76): a fast load-pressure rise briefly cuts the meter-in flow,
    which damps oscillations of the load.
    """
    rate = 1.0 / P.compensator_time_constant
    if metering and p_port + P.compensator_pressure < p_gallery:
        return (p_port + P.compensator_pressure - p_comp) * rate, rate
    return (p_gallery - p_comp) * rate, 0.0


@njit(cache=True, error_model="numpy")
def hose_rates(pressure, void_volume, net_inflow, capacitance, vapour_gauge):
    """Rates of a hose's pressure [Pa/s] and vapour void [m^3/s] for a net inflow [m^3/s].

    Mass continuity through cavitation, the discrete vapour-cavity model of column separation
    (Wylie & Streeter, *Fluid Transients in Systems*, 1993, the chapter on column separation:
    below the vapour pressure the liquid no longer fills the volume): at the floor an outflow opens a void ``V_void' = -Q_net`` and the pressure holds
    (Fig. 48: the rod pressure "dives down to zero"); an inflow first refills the void, and the
    pressure rises only once it is gone.  Above the floor ``C p' = Q_net``.

    Parameters
    ----------
    pressure : float  [Pa] gauge
    void_volume : float  [m^3] (>= 0)
    net_inflow : float  [m^3/s] valve flow minus motor, leakage and relief flows
    capacitance : float  [m^3/Pa] V / beta_eff
    vapour_gauge : float  [Pa] the floor, gauge
    """
    if pressure <= vapour_gauge and (void_volume > 0.0 or net_inflow < 0.0):
        return 0.0, -net_inflow  # parted column: the void takes the flow, the floor holds
    return net_inflow / capacitance, 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _stiffness(p, P):
    """Effective bulk modulus at gauge ``p`` and its slope d/dp [Pa, 1] (0 at the vapour floor)."""
    p_abs = p + P.atmospheric
    floor = P.vapour_gauge + P.atmospheric
    if p_abs <= floor:
        return effective_bulk_modulus(floor, P.bulk_modulus, P.air_pressure), 0.0
    return bulk_modulus_slope(p_abs, P.bulk_modulus, P.air_pressure)


@njit(cache=True, inline="always", error_model="numpy")
def _motor_unit(x, port, u_tq, q_port, slope_port, comp_slope, line, P, mu, dx, jac):
    """Derivatives of one motor unit and its hose; returns (port pressure [Pa], heat [W],
    drive torque [N*m]: hydraulic less electric and viscous, static friction level [N*m]).

    ``port`` 0 (A) or 1 (B); ``comp_slope`` d(q_port)/d(p_comp) [m^3/(s*Pa)] of the meter-in
    flow.  ``line`` is 1 when the transducer sits at the valve port, 3 ft of hose from the
    motor (p. 37), 0 when it sits at the motor (the bench of Fig. 12).
    """
    iw, ith, ip, itq, ivoid = (W_A, TH_A, P_A, TQ_A, VOID_A) if port == 0 else (W_B, TH_B, P_B, TQ_B, VOID_B)
    jwp, jwt = J_WP_A + port, J_WT_A + port
    w, th, p, tq = x[iw], x[ith], x[ip], x[itq]
    kd = P.displacement * displacement_factor(th, P.tooth_count, P.displacement_ripple)
    leak_c = P.leakage / mu * leakage_factor(th, P.tooth_count, P.leakage_ripple, P.leakage_sharpness, P.once_per_rev_leakage)
    q_leak = leak_c * p
    over = p - P.relief_pressure
    q_relief = P.relief_gain * smooth_positive(over, RELIEF_WIDTH_PA)
    relief_slope = P.relief_gain * 0.5 * (1.0 + over / math.sqrt(over * over + RELIEF_WIDTH_PA * RELIEF_WIDTH_PA))
    beta, beta_slope = _stiffness(p, P)
    cap = P.hose_volume / beta
    net = q_port - kd * w - q_leak - q_relief
    dx[ip], dx[ivoid] = hose_rates(p, x[ivoid], net, cap, P.vapour_gauge)
    jac[ip] = (slope_port - leak_c - relief_slope) / cap + net * beta_slope / P.hose_volume
    if dx[ivoid] == 0.0:  # the column holds: the chamber and the shaft drive the hose's pressure
        jac[J_PC_A + port] = comp_slope / cap
        jac[J_PW_A + port] = -kd / cap
    else:  # parted: the shaft's displacement flow opens or fills the void
        jac[J_VW_A + port] = kd
    # shaft: the gear unit's torque on the port pressure drives w > 0 (motor absorbs oil)
    drive = kd * p - tq - P.viscous * mu * w
    kinetic, static = friction_levels(p, P.displacement, P.coulomb, P.pressure_friction, P.breakaway, P.stribeck, w)
    if abs(w) < P.stick_speed and abs(drive) <= static:
        dx[iw] = -w / STICK_RELAX_S  # Karnopp: stuck, friction balances the drive
        friction_power = 0.0
    else:
        direction = math.copysign(1.0, w) if abs(w) >= P.stick_speed else math.copysign(1.0, drive)
        dx[iw] = (drive - kinetic * direction) / P.inertia
        jac[jwp], jac[jwt] = kd / P.inertia, -1.0 / P.inertia
        friction_power = kinetic * abs(w)
    dx[ith] = w
    dx[itq] = (u_tq - tq) / P.torque_time_constant
    p_port = p + line * (P.line_laminar * mu * q_port + P.line_turbulent * q_port * abs(q_port))
    heat = q_leak * p + abs((p_port - p) * q_port) + q_relief * p + friction_power + P.viscous * mu * w * w
    return p_port, heat, drive, static


@njit(cache=True, inline="always", error_model="numpy")
def plant_rhs(x, u, P, dx, jac, aux):
    """Plant derivatives ``dx``, the Jacobian entries :func:`advance` uses ``jac`` and algebraic
    outputs ``aux``.

    ``jac`` (float64[NJ]): the pressure states' and compensator chambers' diagonal entries
    dp'/dp at their state index, then the couplings ``J_*`` (shaft to hose and torque, hose to compensator chamber and back).

    Parameters
    ----------
    x : float64[NX]  state (see STATE_NAMES; SI)
    u : float64[NU]  held inputs: amplifier torques [N*m], valve command [V], Moog command
        [-1..1], bench sources on ports A, B (NaN: the valve feeds the port; see
        :func:`_bench_source`), bench supply pressures [Pa] (<= 0: ideal flow source)
    P : PlantParams
    """
    mu = viscosity_ratio(x[TEMP], P.reference_temperature, P.viscosity_coefficient)
    for i in range(NJ):
        jac[i] = 0.0
    spool = x[SPOOL]
    p_gal = x[P_GAL]
    # valve -> ports (spool > 0: P->A, B->T; spool < 0: P->B, A->T)
    opening = spool_opening(spool, P.overlap, P.opening_exponent)  # both ports' edges
    q_a, s_a, in_a = _port_flow(x[P_A], x[COMP_A], opening, spool > 0.0, P, mu)
    q_b, s_b, in_b = _port_flow(x[P_B], x[COMP_B], opening, spool < 0.0, P, mu)
    if not math.isnan(u[U_BENCH_A]):
        (q_a, s_a), in_a = _bench_source(x[P_A], u[U_BENCH_A], u[U_BENCH_PS_A], P), False
    if not math.isnan(u[U_BENCH_B]):
        (q_b, s_b), in_b = _bench_source(x[P_B], u[U_BENCH_B], u[U_BENCH_PS_B], P), False
    line_a = 0.0 if u[U_BENCH_PS_A] > 0.0 and not math.isnan(u[U_BENCH_A]) else 1.0
    line_b = 0.0 if u[U_BENCH_PS_B] > 0.0 and not math.isnan(u[U_BENCH_B]) else 1.0
    # a metering meter-in flow depends on the chamber as on the hose, with the opposite sign
    cs_a = -s_a if in_a and q_a > 0.0 else 0.0
    cs_b = -s_b if in_b and q_b > 0.0 else 0.0
    pport_a, heat_a, aux[X_DRIVE_A], aux[X_STATIC_A] = _motor_unit(x, 0, u[U_TQ_A], q_a, s_a, cs_a, line_a, P, mu, dx, jac)
    pport_b, heat_b, aux[X_DRIVE_B], aux[X_STATIC_B] = _motor_unit(x, 1, u[U_TQ_B], q_b, s_b, cs_b, line_b, P, mu, dx, jac)
    dx[COMP_A], jac[J_CP_A] = _compensator_rate(x[COMP_A], pport_a, p_gal, in_a and q_a > 0.0, P)
    dx[COMP_B], jac[J_CP_B] = _compensator_rate(x[COMP_B], pport_b, p_gal, in_b and q_b > 0.0, P)
    jac[COMP_A] = jac[COMP_B] = -1.0 / P.compensator_time_constant  # the chamber's own lag
    # open-centre inlet with load sensing: the gallery stays standby above the LS pressure
    p_ls = 0.0
    if in_a:
        p_ls = pport_a
    elif in_b:
        p_ls = pport_b
    over = p_gal - p_ls - P.standby
    q_bypass = P.bypass_gain * smooth_positive(over, BYPASS_WIDTH_PA)
    bypass_slope = P.bypass_gain * 0.5 * (1.0 + over / math.sqrt(over * over + BYPASS_WIDTH_PA * BYPASS_WIDTH_PA))
    q_meter_in = (q_a if in_a else 0.0) + (q_b if in_b else 0.0)
    # supply: Moog valve -> orifice meter -> gallery
    q_moog, s_moog = moog_flow(x[MOOG_X], P.source_pressure, x[P_UP], P.moog_gain, P.transition_pressure)
    q_orif, s_orif = regularized_orifice_flow(x[P_UP] - p_gal, P.orifice_coefficient, P.transition_pressure)
    b_up, bs_up = _stiffness(x[P_UP], P)
    b_gal, bs_gal = _stiffness(p_gal, P)
    net_up, net_gal = q_moog - q_orif, q_orif - q_meter_in - q_bypass
    dx[P_UP] = b_up / P.volume_upstream * net_up
    jac[P_UP] = (b_up * (s_moog - s_orif) + bs_up * net_up) / P.volume_upstream
    dx[P_GAL] = b_gal / P.volume_gallery * net_gal
    jac[P_GAL] = (-b_gal * (s_orif + bypass_slope) + bs_gal * net_gal) / P.volume_gallery
    for i in (P_UP, P_GAL):
        if x[i] <= P.vapour_gauge and dx[i] < 0.0:
            dx[i] = 0.0
    # PVES spool: first-order position loop with a rate limit
    target = min(1.0, max(-1.0, (P.valve_neutral - u[U_VALVE]) / P.valve_offset))
    rate = (target - spool) / P.spool_time_constant
    dx[SPOOL] = min(P.spool_rate, max(-P.spool_rate, rate))
    # Moog spool: second order toward the clipped command
    cmd = min(1.0, max(-1.0, u[U_MOOG]))
    dx[MOOG_X] = x[MOOG_V]
    dx[MOOG_V] = P.moog_wn * P.moog_wn * (cmd - x[MOOG_X]) - 2.0 * P.moog_zeta * P.moog_wn * x[MOOG_V]
    dx[Q_TURB] = (q_orif - x[Q_TURB]) / P.turbine_time_constant
    heat = heat_a + heat_b + q_orif * (x[P_UP] - p_gal) + q_bypass * max(p_gal, 0.0)
    heat += max(q_meter_in, 0.0) * max(p_gal - p_ls, 0.0)
    if not in_a:
        heat += abs(q_a) * max(pport_a, 0.0)
    if not in_b:
        heat += abs(q_b) * max(pport_b, 0.0)
    dx[TEMP] = (heat - P.cooling * (x[TEMP] - P.ambient)) / P.heat_capacity
    dx[RC_A] = P.rc_omega * (pport_a - x[RC_A])
    dx[RC_B] = P.rc_omega * (pport_b - x[RC_B])
    dx[RC_UP] = P.rc_omega * (x[P_UP] - x[RC_UP])
    dx[RC_GAL] = P.rc_omega * (p_gal - x[RC_GAL])
    aux[X_Q_A] = q_a
    aux[X_Q_B] = q_b
    aux[X_PPORT_A] = pport_a
    aux[X_PPORT_B] = pport_b
    aux[X_Q_MOOG] = q_moog
    aux[X_Q_ORIF] = q_orif
    aux[X_Q_BYPASS] = q_bypass
    aux[X_HEAT] = heat
