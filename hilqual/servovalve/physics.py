"""Physics of the servo-valve load simulator's own parts, as short pure functions (SI).

The load simulator of Ramden et al. (thesis ch. II, p. 11-12, Fig. 5): per work port of the
valve under test two high-performance servo valves, one from a supply into the port and one
from the port to tank, so that "the pressure or flow at each port of the test valve [can] be
controlled independently, with flow going in either direction" (p. 12).  The valve under
test, its pump, the port hoses, the oil and the transducers are the motor rig's
(:mod:`hilqual.rig.physics`, :mod:`hilqual.rig.plant`); this module adds the servo valves and
the flow meter.  Compiled with numba; callable from Python for tests.
"""

from __future__ import annotations

import math

from numba import njit

from hilqual.rig.physics import regularized_orifice_flow, series_restriction_flow
from hilqual.rig.plant import LAMINAR_FLOOR_SHARE

__all__ = ["land_flow", "spool_acceleration", "opening_for_flow", "meter_pressure_drop",
           "metered_flow", "split_flow_demand", "line_pressure_drop"]


@njit(cache=True)
def land_flow(opening, pressure_drop, flow_gain, leakage_gain, transition_pressure,
              series_turbulent=0.0):
    """Flow through one metering land of a servo valve and its slope [m^3/s, m^3/(s*Pa)].

    ``Q = (K max(x, 0) + c_l) sqrt(dp_land)``: the turbulent orifice of the open land
    (Merritt, *Hydraulic Control Systems*, 1967, eq. 5-1; ``K`` = rated flow / sqrt(rated
    land drop), the rating of Moog's catalogues) plus the leakage past the lands at null
    (Moog's "internal leakage", taken at its null value whatever the opening: an upper
    bound).  With ``series_turbulent`` > 0 the land sits behind an orifice of drop
    ``K_s Q|Q|`` (the flow meter): the total drop is shared, solved in closed form by
    :func:`hilqual.rig.physics.series_restriction_flow`.  The sign follows the drop.

    Parameters
    ----------
    opening : float  [-] spool position, 1 = fully open, <= 0 closed (overlapped)
    pressure_drop : float  [Pa] across land and meter, in the direction of flow
    flow_gain : float  [m^3/(s*Pa^0.5)] K
    leakage_gain : float  [m^3/(s*Pa^0.5)] c_l
    transition_pressure : float  [Pa] sets the small laminar floor that keeps the slope finite
    series_turbulent : float  [Pa*s^2/m^6] K_s of the orifice in series (0: none)
    """
    gain = flow_gain * max(opening, 0.0) + leakage_gain
    if gain <= 0.0:
        return 0.0, 0.0
    # a floor of a thousandth of the orifice's laminar resistance keeps the slope finite at
    # zero drop (as hilqual.rig.plant does for the PVG's edges)
    laminar = LAMINAR_FLOOR_SHARE * math.sqrt(transition_pressure) / gain
    return series_restriction_flow(pressure_drop, gain, laminar, series_turbulent)


@njit(cache=True)
def spool_acceleration(position, velocity, command, natural_frequency, damping):
    """Spool acceleration of a servo valve as a second-order system [1/s^2].

    ``x'' = w_n^2 (u - x) - 2 zeta w_n x'``: the second-order approximation of a two-stage
    servo valve's command-to-spool response (Thayer, "Transfer functions for Moog
    servovalves", Moog Technical Bulletin 103, 1965; -90 deg at ``w_n``, thesis p. 12: the
    simulator's valves have "a 100 % command change bandwidth (-90 deg def.) of 80 Hz", K1).

    Parameters
    ----------
    position : float  [-]
    velocity : float  [1/s]
    command : float  [-] spool command (1 = full opening)
    natural_frequency : float  [rad/s]
    damping : float  [-]
    """
    w = natural_frequency
    return w * w * (command - position) - 2.0 * damping * w * velocity


@njit(cache=True)
def opening_for_flow(flow, pressure_drop, flow_gain, minimum_drop):
    """Spool opening that passes ``flow`` at ``pressure_drop``, unclipped [-].

    The inverse of the valve's flow table (Ramden's lookup table "that related spool
    position and pressure drop to flow", thesis p. 12): ``x = Q / (K sqrt(dp))``, the drop
    taken at least ``minimum_drop`` [Pa] (near zero drop no opening passes the flow: the
    result is large, and the caller's clip to 1 is the valve saturating).

    Parameters
    ----------
    flow : float  [m^3/s] >= 0
    pressure_drop : float  [Pa]
    flow_gain : float  [m^3/(s*Pa^0.5)]
    minimum_drop : float  [Pa]
    """
    return flow / (flow_gain * math.sqrt(max(pressure_drop, minimum_drop)))


@njit(cache=True)
def meter_pressure_drop(flow, meter_coefficient):
    """Drop across the flow meter's orifice [Pa]: ``dp = Q |Q| / k^2``, the orifice equation
    (Merritt 1967, ch. 2) with ``k`` = nominal flow / sqrt(nominal drop).

    Parameters
    ----------
    flow : float  [m^3/s]
    meter_coefficient : float  [m^3/(s*Pa^0.5)]
    """
    return flow * abs(flow) / (meter_coefficient * meter_coefficient)


@njit(cache=True)
def metered_flow(drop_reading, meter_coefficient, transition_pressure):
    """The flow an orifice meter reports from its differential-pressure reading [m^3/s].

    ``Q = k sign(dp) sqrt(|dp|)`` (regularized below ``transition_pressure``).  A zero error
    ``d`` of the transducer gives a reading ``k sqrt(d)`` at zero flow and an error of about
    ``k^2 d / (2 Q)`` at flow ``Q``: an orifice is "ideal for dynamic measurements, but
    fail[s] in steady state" and the simulator's flow errors occur "below 5 l/min"
    (thesis p. 12, K2).  Zero-mean sinusoidal flows pass the small-reading region quickly,
    so their mean error stays small ("flow detection ... accurate even for sinusoidal flows
    with zero mean", p. 12).
    """
    flow, _ = regularized_orifice_flow(drop_reading, meter_coefficient, transition_pressure)
    return flow


@njit(cache=True)
def split_flow_demand(flow_demand):
    """A port's flow demand [m^3/s] (> 0: absorb from the port) -> (from supply, to tank).

    One valve of the pair meters at a time (the "dual layout", thesis p. 12): absorbing
    opens the tank valve, delivering the supply valve.
    """
    if flow_demand >= 0.0:
        return 0.0, flow_demand
    return -flow_demand, 0.0


@njit(cache=True)
def line_pressure_drop(flow, laminar_resistance, turbulent_coefficient):
    """Drop along the port line, ``dp = R Q + K Q |Q|`` [Pa] (thesis p. 37: the motor
    rig's line between the port transducer and its actuator; here with the meter orifice)."""
    return laminar_resistance * flow + turbulent_coefficient * flow * abs(flow)
