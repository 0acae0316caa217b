"""The servo-valve rig's port controllers (1 kHz): a flow demand per port, then the valve pair.

Ramden's simulator runs in "two modes, measuring pressure and controlling flow, or measuring
flow and controlling pressure" (thesis p. 12):

- **flow** (the catalogue's ``speed`` ports: the motor rig's speed reference ``w`` is the
  flow ``k_d w`` a motor would absorb): the demand is the reference itself, realised through
  the valve's flow table (:func:`valve_commands`), as Ramden controls flow;
- **pressure**: the demand is the flow the port passes, as the flow meter reads it
  (fed forward, filtered), plus a proportional correction on the pressure error:
  ``Q = F(Q_meter) + k_p (p - p_ref)`` -- the servo analogue of the motor rig's final design
  (P3: feed-forward plus a small proportional term, thesis p. 36, Fig. 23).  With an exact
  meter the steady error is zero at any flow; a meter error ``e_Q`` leaves an offset
  ``-e_Q / k_p``: the "offset in pressures" at low steady flows that Ramden found (p. 12, K2).

The valve pair is driven through the inverse of its flow table (the lands' openings and their
null leakage) at the pressure the valves see: the port transducer's reading less the line
and meter drop at the metered flow, from the bench's own line values, as the motor rig's
tables know its line.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from numba import njit

from hilqual.servovalve.physics import line_pressure_drop, opening_for_flow, split_flow_demand

__all__ = ["ServoControl", "MODE_OFF", "MODE_PRESSURE", "MODE_FLOW", "pressure_demand",
           "scheduled_gain", "valve_commands"]

MODE_OFF, MODE_PRESSURE, MODE_FLOW = 0, 1, 2


class ServoControl(NamedTuple):
    """Controller constants, flat and SI (built by :func:`hilqual.servovalve.simulate.control`)."""

    dt: float                   # [s] controller step
    pressure_gain: float        # [m^3/(s*Pa)] k_p
    gain_schedule: float        # [s*Pa/m^3] tau beta / (2 V): k_p grows by this x |Q| / dp
    maximum_gain_ratio: float   # [-] cap of the scheduled gain over k_p
    derivative_time: float      # [s] T_d of the lead: k_p T_d on the filtered error rate
    derivative_alpha: float     # [-] pole of the derivative filter, exp(-2 pi f_d dt)
    feedforward_alpha: float    # [-] pole of the metered-flow filter, exp(-2 pi f_c dt)
    flow_gain: float            # [m^3/(s*Pa^0.5)] K of one land (the table)
    leakage_gain: float         # [m^3/(s*Pa^0.5)] null leakage of one land (the table)
    supply_pressure: float      # [Pa] the supply valves' feed (extra or charge supply)
    minimum_drop: float         # [Pa] smallest drop the inverse divides by
    line_laminar: float         # [Pa*s/m^3] line loss at the run's oil temperature
    line_turbulent: float       # [Pa*s^2/m^6] line and meter orifice
    displacement: float         # [m^3/rad] k_d: a speed reference [rad/s] -> a flow


@njit(cache=True)
def scheduled_gain(flow, valve_drop, C):
    """Pressure gain for a port passing ``flow`` [m^3/s] at a valve drop ``valve_drop`` [Pa]
    [m^3/(s*Pa)].

    A land metering ``Q`` at drop ``dp`` passes ``Q/(2 dp)`` more per pascal (the valve's
    flow-pressure coefficient K_c, Merritt 1967 ch. 5); the valve inverse cancels it only
    after its lag ``tau`` (spool, read-out, controller step), so at flow the port behaves
    as if ``K_c tau`` of capacitance stood beside the hose's ``V/beta``.  The gain grows in
    proportion, ``k_p (1 + K_c tau beta / V)``, capped at ``maximum_gain_ratio``, so the
    loop's crossover stays where it is at zero flow.
    """
    ratio = 1.0 + C.gain_schedule * abs(flow) / max(valve_drop, C.minimum_drop)
    return C.pressure_gain * min(ratio, C.maximum_gain_ratio)


@njit(cache=True)
def pressure_demand(state, reference, pressure, metered_flow, C):
    """Flow demand of a pressure-controlled port [m^3/s] (> 0 absorbs); updates ``state``.

    ``Q = F(Q_meter) + k_p (e + T_d D(e))``, ``e = p - p_ref``: the metered flow through a
    first-order filter (pole ``C.feedforward_alpha``), and a proportional term with a lead
    (the error's rate through a first-order filter, pole ``C.derivative_alpha``), as the
    motor rig's P3 has its derivative through a 40 Hz filter (thesis p. 35).

    ``state``: [filtered metered flow, filtered error rate, previous error].
    Parameters: reference, pressure [Pa] (the transducer), metered_flow [m^3/s]
    (valve -> port, as the meter reads it).
    """
    a, b = C.feedforward_alpha, C.derivative_alpha
    error = pressure - reference
    state[0] = a * state[0] + (1.0 - a) * metered_flow
    state[1] = b * state[1] + (1.0 - b) * (error - state[2]) / C.dt
    state[2] = error
    at_valves = pressure - line_pressure_drop(metered_flow, C.line_laminar, C.line_turbulent)
    drop = at_valves if state[0] >= 0.0 else C.supply_pressure - at_valves
    gain = scheduled_gain(state[0], drop, C)
    return state[0] + gain * (error + C.derivative_time * state[1])


@njit(cache=True)
def valve_commands(demand, pressure, line_flow, C):
    """Spool commands of the supply and tank valves for a flow demand, and the flow the
    supply land is asked to meter.

    Parameters
    ----------
    demand : float  [m^3/s] > 0 absorb from the port, < 0 deliver into it
    pressure : float  [Pa] the port transducer
    line_flow : float  [m^3/s] the metered flow, for the line and meter drop

    Returns
    -------
    supply, tank : float  [-] commands 0..1
    from_supply : float  [m^3/s] the supply land's share of the demand (beyond its leakage)
    """
    at_valves = pressure - line_pressure_drop(line_flow, C.line_laminar, C.line_turbulent)
    supply_drop = C.supply_pressure - at_valves
    # the table knows the lands' null leakage: what the metering edges must add to it
    leak = C.leakage_gain * (math.sqrt(max(at_valves, 0.0)) - math.sqrt(max(supply_drop, 0.0)))
    from_supply, to_tank = split_flow_demand(demand - leak)
    supply = opening_for_flow(from_supply, supply_drop, C.flow_gain, C.minimum_drop)
    tank = opening_for_flow(to_tank, at_valves, C.flow_gain, C.minimum_drop)
    return min(supply, 1.0), min(tank, 1.0), from_supply
