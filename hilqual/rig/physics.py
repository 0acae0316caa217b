"""Physics of the rig's parts as short, pure functions (SI units in, SI units out).

Each function is compiled with numba so the engine's inner loop can call it, and is callable
from Python for tests.  Pressures are gauge [Pa] unless a name says ``abs``; flows [m^3/s];
torques [N*m]; speeds [rad/s]; temperatures [degC] (only differences enter the physics).
"""

from __future__ import annotations

import math

from numba import njit

__all__ = [
    "viscosity_ratio",
    "effective_bulk_modulus",
    "bulk_modulus_slope",
    "displacement_factor",
    "leakage_factor",
    "regularized_orifice_flow",
    "series_restriction_flow",
    "spool_opening",
    "moog_flow",
    "friction_levels",
    "smooth_positive",
]

TWO_PI = 2.0 * math.pi


@njit(cache=True, error_model="numpy")
def viscosity_ratio(temperature_c, reference_temperature_c, temperature_coefficient):
    """Oil viscosity relative to its value at the reference temperature [-].

    ``mu(T)/mu(T_ref) = exp(-b (T - T_ref))`` -- the exponential (Reynolds) law, adequate over
    20-60 degC for mineral oil.  Thesis p. 37 and Fig. 19: warmer oil, lower line losses.

    Parameters
    ----------
    temperature_c, reference_temperature_c : float  [degC]
    temperature_coefficient : float  [1/K]
    """
    return math.exp(-temperature_coefficient * (temperature_c - reference_temperature_c))


@njit(cache=True, error_model="numpy")
def effective_bulk_modulus(pressure_abs, bulk_modulus, air_pressure):
    """Effective bulk modulus of oil with entrained air in a hose [Pa].

    ``beta_eff = beta * (1 - exp(-p_abs / p_air))``: the stiffness the hose and oil have at
    high pressure, falling toward zero as the absolute pressure drops and entrained air
    expands (a smooth stand-in for the isothermal air-fraction models of Merritt,
    *Hydraulic Control Systems*, 1967, §2.4).

    Parameters
    ----------
    pressure_abs : float  [Pa] absolute pressure (already floored at vapour pressure)
    bulk_modulus : float  [Pa] high-pressure effective bulk modulus
    air_pressure : float  [Pa] absolute pressure scale of the softening
    """
    return bulk_modulus * (1.0 - math.exp(-pressure_abs / air_pressure))


@njit(cache=True, error_model="numpy")
def bulk_modulus_slope(pressure_abs, bulk_modulus, air_pressure):
    """:func:`effective_bulk_modulus` and its slope d(beta_eff)/d(p_abs) [Pa, 1].

    The slope enters the hose's Jacobian: ``p' = beta_eff(p) Q / V`` changes with p also
    through the oil's stiffness, steeply at low pressure where the entrained air yields.
    """
    decay = math.exp(-pressure_abs / air_pressure)
    return bulk_modulus * (1.0 - decay), bulk_modulus * decay / air_pressure


@njit(cache=True, error_model="numpy")
def displacement_factor(shaft_angle, tooth_count, ripple_peak_to_peak):
    """Instantaneous displacement of an external gear unit relative to its mean [-].

    Within each tooth pitch the delivered volume per angle varies parabolically with the
    position of the contact point (Manring & Kasaragadda, "The theoretical flow ripple of an
    external gear pump", thesis ref. [1]); the cusp between pitches is the non-linearity that
    makes the pressure spikes of Fig. 29.  The same factor multiplies flow (k_d*omega) and
    torque (k_d*p), so the unit conserves energy.  (The slow once-per-revolution variation of
    Fig. 30 is a leakage term: :func:`leakage_factor`.)

    Parameters
    ----------
    shaft_angle : float  [rad]
    tooth_count : float  [-]
    ripple_peak_to_peak : float  [-] (max - min) / mean of the tooth ripple
    """
    phase = tooth_count * shaft_angle / TWO_PI
    phi = phase - math.floor(phase)  # position within the pitch, 0..1
    parabola = 1.0 / 12.0 - (phi - 0.5) ** 2  # zero mean over a pitch
    return 1.0 + ripple_peak_to_peak * 4.0 * parabola


@njit(cache=True, error_model="numpy")
def leakage_factor(shaft_angle, tooth_count, extra_leakage, sharpness, once_per_rev):
    """Leakage of the gear unit relative to its mean-position value [-].

    Thesis p. 50: "at certain positions, almost no pressure can be exerted and leakage flow
    increases dramatically".  Modelled as a narrow window at the tooth-mesh position, once per
    pitch: ``1 + extra * exp(-sharpness pi^2 d^2)``, ``d`` the distance to the mesh position in
    pitches (-1/2..1/2) -- the Gaussian limit of ``((1 + cos 2 pi d) / 2) ** sharpness``, one
    exponential instead of a cosine and a power.  Plus a once-per-revolution term
    ``once_per_rev * cos(theta)``: a shaft running eccentric in its bores by ``e`` changes the
    gears' radial tip clearance ``h`` over each revolution, and laminar leakage goes with
    ``h^3`` (plane Poiseuille flow through a narrow gap; Merritt, *Hydraulic Control
    Systems*, 1967, ch. 3), so the first harmonic of the leakage is about ``3 e / h`` of its mean.  It is
    "a slower overall oscillation in pressure" seen "at low speed" (thesis p. 51, Fig. 30):
    at zero flow the leakage is the whole flow, at running speed a few per mille of it.

    Parameters
    ----------
    shaft_angle : float  [rad]
    tooth_count : float  [-]
    extra_leakage : float  [-] extra leakage at the worst mesh position / mean
    sharpness : float  [-] how narrow the mesh window is
    once_per_rev : float  [-] amplitude of the once-per-revolution leakage term (< 1)
    """
    phase = tooth_count * shaft_angle / TWO_PI
    d = phase - math.floor(phase + 0.5)
    return (1.0 + extra_leakage * math.exp(-sharpness * math.pi * math.pi * d * d)
            + once_per_rev * math.cos(shaft_angle))


@njit(cache=True, error_model="numpy")
def regularized_orifice_flow(pressure_drop, coefficient, transition_pressure):
    """Turbulent orifice flow ``Q = k sqrt(dp)`` made smooth and laminar near zero.

    ``Q = k dp / (dp^2 + dp_t^2)^(1/4)``: equal to ``k sqrt(|dp|) sign(dp)`` for
    ``|dp| >> dp_t`` and linear in dp below it (laminar), so the slope stays finite.

    Parameters
    ----------
    pressure_drop : float  [Pa]
    coefficient : float  [m^3/(s*Pa^0.5)]
    transition_pressure : float  [Pa]

    Returns
    -------
    flow : float  [m^3/s]
    slope : float  [m^3/(s*Pa)] dQ/d(dp)
    """
    s = pressure_drop * pressure_drop + transition_pressure * transition_pressure
    root = math.sqrt(math.sqrt(s))
    flow = coefficient * pressure_drop / root
    slope = coefficient * (1.0 / root - 0.5 * pressure_drop * pressure_drop / (root * s))
    return flow, slope


@njit(cache=True, error_model="numpy")
def series_restriction_flow(pressure_drop, orifice_coefficient, laminar_resistance, turbulent_coefficient):
    """Flow through an orifice in series with a hose line, given the total drop.

    The drop is ``dp = Q^2/k^2 + R Q + K Q^2`` (orifice, laminar and turbulent line loss;
    thesis p. 37: "Q = k sqrt(P2 - P1) ... also a function of temperature"), solved in closed
    form for ``Q >= 0``; the sign follows the drop.  R > 0 keeps the slope finite at dp = 0.

    Parameters
    ----------
    pressure_drop : float  [Pa]
    orifice_coefficient : float  [m^3/(s*Pa^0.5)]  (0: closed)
    laminar_resistance : float  [Pa*s/m^3]
    turbulent_coefficient : float  [Pa*s^2/m^6]

    Returns
    -------
    flow : float  [m^3/s]
    slope : float  [m^3/(s*Pa)] dQ/d(dp)
    """
    if orifice_coefficient <= 0.0:
        return 0.0, 0.0
    a = 1.0 / (orifice_coefficient * orifice_coefficient) + turbulent_coefficient
    dp = abs(pressure_drop)
    r = laminar_resistance
    q = 2.0 * dp / (r + math.sqrt(r * r + 4.0 * a * dp))
    slope = 1.0 / (r + 2.0 * a * q)
    if pressure_drop < 0.0:
        q = -q
    return q, slope


@njit(cache=True, error_model="numpy")
def spool_opening(spool_position, overlap, exponent):
    """Opening of the metering edges of a proportional spool [0..1].

    ``((|s| - s0) / (1 - s0)) ** n`` clipped: no flow inside the overlap (the deadband, R14:
    "flow starts at 5.5"), then a progressive opening (metering notches: ``n > 1`` gives the
    fine control near the deadband of PVG spools).  The sign of ``s`` selects the direction.
    """
    x = (abs(spool_position) - overlap) / (1.0 - overlap)
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x ** exponent


@njit(cache=True, error_model="numpy")
def moog_flow(spool, supply_pressure, outlet_pressure, flow_gain, transition_pressure):
    """Servo-valve flow ``Q = K x sqrt(dp)`` (Merritt 1967, eq. 5-1), used as a 3-way valve.

    ``x > 0`` connects the source to the outlet, ``x < 0`` the outlet to tank.

    Returns
    -------
    flow : float  [m^3/s] into the outlet node
    slope : float  [m^3/(s*Pa)] d(flow)/d(outlet_pressure)
    """
    if spool >= 0.0:
        q, s = regularized_orifice_flow(supply_pressure - outlet_pressure, flow_gain * spool, transition_pressure)
        return q, -s
    q, s = regularized_orifice_flow(outlet_pressure, -flow_gain * spool, transition_pressure)
    return -q, -s


@njit(cache=True, error_model="numpy")
def friction_levels(pressure, displacement, coulomb_torque, pressure_friction, breakaway_ratio,
                    stribeck_speed, speed):
    """Kinetic and static friction torque magnitudes of the motor pair [N*m].

    Coulomb friction grows with the ideal torque ``k_d |p|`` (mechanical efficiency of the
    gear unit) and rises toward the breakaway level at low speed (Stribeck), the effect the
    low-speed compensation of Fig. 21 (p. 40) corrects: "increased torque at low speeds is
    most likely due to static friction effects".

    Returns
    -------
    kinetic : float  [N*m] Coulomb + Stribeck level at this speed
    static : float  [N*m] breakaway level (for the Karnopp stick test)
    """
    coulomb = coulomb_torque + pressure_friction * displacement * abs(pressure)
    static = breakaway_ratio * coulomb
    ratio = speed / stribeck_speed
    kinetic = coulomb + (static - coulomb) * math.exp(-ratio * ratio)
    return kinetic, static


@njit(cache=True, error_model="numpy")
def smooth_positive(x, width):
    """``max(x, 0)`` rounded over ``width`` (same units as x): a soft relief or bypass edge.

    ``0.5 (x + sqrt(x^2 + w^2))``: tends to 0 below the edge and to x above it, w/2 at x = 0.
    """
    return 0.5 * (x + math.sqrt(x * x + width * width))
