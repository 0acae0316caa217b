"""The infinite single-rod cylinder, in both causalities (thesis ch. V, Figs. 41–50).

Sign convention (docs/CONTRACTS.md): ``x`` grows on extension (cap chamber grows); port A is
the rod side, port B the cap side; the motor speed references are
``ω_A = −A_rod·ẋ/k_d`` and ``ω_B = +A_cap·ẋ/k_d``.  The thesis writes its force balance
(p. 68, Fig. 42) with the opposite sign of x (rod-in flow = positive velocity):
``M ẍ_t = P_rod A_rod − P_cap A_cap − k_f ẋ_t``; with ``x = −x_t`` this is

    M ẍ = P_cap A_cap − P_rod A_rod − k_f ẋ.

**Flow-to-pressure** (kind 1; Figs. 42–43): the rod motor's reported speed gives the
cylinder velocity, a differentiator over ``W`` = 10 samples, ``(ẋ[k] − ẋ[k−W])/(W·dt)``
(p. 68), gives the acceleration, a first-order low-pass filter (bilinear transform of
``ω_c/(s + ω_c)``, unity DC gain; "extensive filtering", p. 68 — the thesis gives no
cut-off, ours is a parameter) smooths it, and the force balance gives the desired rod
pressure.  Port A: PRESSURE mode; port B: SPEED mode, ``ω_B = A_cap ẋ/k_d`` (continuity,
p. 68: Q_rod/A_rod = Q_cap/A_cap).

**Pressure-to-flow** (kind 2; Figs. 46–47): the measured pressures give the force balance,
ẍ is integrated exactly over the step for constant pressures (viscous friction solved
analytically, so a negative friction, C5, is integrated without error), and both motors are
on SPEED mode.

Parameter layout (``params``, float64[:]), shared by both kinds:

====  ===============================  ===========================================
 idx  name                             meaning
====  ===============================  ===========================================
 0    mass_kg                          virtual mass M [kg]
 1    area_rod_m2                      rod-side annulus area A_rod [m²]
 2    area_cap_m2                      cap-side area A_cap [m²]
 3    viscous_friction_n_s_m           k_f [N·s/m] (may be negative)
 4    displacement_m3_rad              motor displacement k_d [m³/rad]
 5    differentiator_window            W [samples] (kind 1)
 6    filter_cutoff_hz                 acceleration filter cut-off [Hz]; 0 = off (kind 1)
 7    pressure_floor_pa                lowest desired pressure [Pa] (kind 1)
====  ===============================  ===========================================

State layouts: kind 1 ``[filtered_acc, raw_acc_previous, ring_index, v[k−W] … v[k−1]]``
(length 3 + W); kind 2 ``[velocity_m_s, position_m]``.
"""

import math

import numba
import numpy as np

from hilqual.units import cylinder_to_per_normalized
from hilqual.environments.base import Environment, ParameterModel, PortModes, quantity

__all__ = [
    "cylinder_velocity_from_rod_speed",
    "motor_speed_rod",
    "motor_speed_cap",
    "cylinder_force",
    "viscous_friction_force",
    "window_derivative",
    "lowpass_first_order",
    "desired_rod_pressure",
    "velocity_update",
    "flow_to_pressure_step",
    "pressure_to_flow_step",
    "InfiniteCylinderFlowToPressure",
    "InfiniteCylinderPressureToFlow",
]

P_MASS, P_AREA_ROD, P_AREA_CAP, P_FRICTION, P_DISPLACEMENT = 0, 1, 2, 3, 4
P_WINDOW, P_CUTOFF, P_FLOOR = 5, 6, 7
N_PARAMS = 8

S_ACC, S_ACC_IN, S_INDEX, S_BUFFER = 0, 1, 2, 3   # kind 1
S_VELOCITY, S_POSITION = 0, 1                      # kind 2

M_P_A, M_P_B, M_OMEGA_A, M_OMEGA_B, M_VALVE = 0, 1, 2, 3, 4


@numba.njit(cache=True)
def cylinder_velocity_from_rod_speed(omega_rod, area_rod, displacement):
    """Cylinder velocity from the rod-side motor speed (CONTRACTS.md; p. 68 continuity).

    Parameters
    ----------
    omega_rod : float
        Rod-side motor speed ω_A [rad/s], > 0 when it absorbs oil from the valve.
    area_rod : float
        A_rod [m²].
    displacement : float
        k_d [m³/rad].

    Returns
    -------
    float
        ẋ [m/s], > 0 on extension.
    """
    return -displacement * omega_rod / area_rod  # ω_A = −A_rod·ẋ/k_d


@numba.njit(cache=True)
def motor_speed_rod(velocity, area_rod, displacement):
    """Rod-side motor speed reference ω_A = −A_rod·ẋ/k_d [rad/s] for ẋ [m/s]."""
    return -area_rod * velocity / displacement


@numba.njit(cache=True)
def motor_speed_cap(velocity, area_cap, displacement):
    """Cap-side motor speed reference ω_B = +A_cap·ẋ/k_d [rad/s] for ẋ [m/s]."""
    return area_cap * velocity / displacement


@numba.njit(cache=True)
def cylinder_force(pressure_rod, pressure_cap, area_rod, area_cap):
    """Hydraulic force on the piston, positive extending [N].

    ``F = P_cap·A_cap − P_rod·A_rod`` (thesis p. 68 with x positive on extension);
    pressures [Pa] (gauge), areas [m²].
    """
    return pressure_cap * area_cap - pressure_rod * area_rod


@numba.njit(cache=True)
def viscous_friction_force(velocity, viscous_friction):
    """Viscous friction ``k_f·ẋ`` [N] opposing velocity ẋ [m/s]; k_f [N·s/m] (p. 68)."""
    return viscous_friction * velocity


@numba.njit(cache=True)
def window_derivative(value_now, value_window_ago, window, dt):
    """Backward difference over ``window`` samples (thesis p. 68).

    ``(u[k] − u[k−W]) / (W·dt)``: "subtract the current sample from one delayed 10 units
    instead of 1 in the differentiator".  Exact on a ramp; delays by W·dt/2.

    Parameters
    ----------
    value_now, value_window_ago : float
        u[k] and u[k−W] [any unit].
    window : float
        W [samples].
    dt : float
        Sample time [s].
    """
    return (value_now - value_window_ago) / (window * dt)


@numba.njit(cache=True)
def lowpass_first_order(value, value_previous, output_previous, cutoff, dt):
    """First-order low-pass filter, one sample (bilinear transform, prewarped).

    Discretises ``ω_c/(s + ω_c)`` with ``c = tan(π f_c dt)``:
    ``y[k] = (c·(u[k] + u[k−1]) − (c − 1)·y[k−1]) / (c + 1)``; unity gain at DC, so a
    constant input (the acceleration of a velocity ramp) passes exactly.

    Parameters
    ----------
    value, value_previous : float
        u[k], u[k−1].
    output_previous : float
        y[k−1].
    cutoff : float
        f_c [Hz]; ``<= 0`` returns ``value`` unfiltered.
    dt : float
        Sample time [s].
    """
    if cutoff <= 0.0:
        return value
    c = math.tan(math.pi * cutoff * dt)
    return (c * (value + value_previous) - (c - 1.0) * output_previous) / (c + 1.0)


@numba.njit(cache=True)
def desired_rod_pressure(acceleration, velocity, pressure_cap, mass, area_rod, area_cap,
                         viscous_friction):
    """Rod pressure that produces ``acceleration`` (inverse dynamics, thesis p. 68).

    ``P_rod = (P_cap·A_cap − k_f·ẋ − M·ẍ) / A_rod``.

    Parameters
    ----------
    acceleration : float
        ẍ [m/s²], > 0 extending.
    velocity : float
        ẋ [m/s].
    pressure_cap : float
        Measured cap pressure [Pa].
    mass : float
        M [kg].
    area_rod, area_cap : float
        [m²].
    viscous_friction : float
        k_f [N·s/m].

    Returns
    -------
    float
        Desired rod pressure [Pa].
    """
    return (pressure_cap * area_cap - viscous_friction * velocity - mass * acceleration) / area_rod


@numba.njit(cache=True)
def velocity_update(velocity, force, mass, viscous_friction, dt):
    """Velocity after one step of ``M v̇ = F − k_f v`` with F held constant [m/s].

    Exact solution: ``v₁ = v₀ + (F − k_f v₀)/M · dt · φ(k_f dt/M)`` with
    ``φ(z) = (1 − e^{−z})/z`` (φ(0) = 1), so friction of either sign (C5: negative) and
    zero friction are integrated without discretisation error.

    Parameters
    ----------
    velocity : float
        v₀ [m/s].
    force : float
        Hydraulic force F [N].
    mass : float
        M [kg].
    viscous_friction : float
        k_f [N·s/m].
    dt : float
        Step [s].
    """
    z = viscous_friction * dt / mass
    if abs(z) < 1e-8:
        phi = 1.0 - 0.5 * z
    else:
        phi = -math.expm1(-z) / z
    return velocity + (force - viscous_friction * velocity) / mass * dt * phi


@numba.njit(cache=True)
def flow_to_pressure_step(params, state, measured, out, dt):
    """One 1 ms step of the flow-to-pressure cylinder (kind 1; Figs. 42–43, p. 66–68).

    ``out = [desired rod pressure [Pa] (port A, pressure), cap speed [rad/s] (port B, speed),
    velocity_m_s, acceleration_m_s2, acceleration_raw_m_s2, desired_pressure_rod_pa,
    desired_speed_cap_rad_s, cylinder_force_n, friction_force_n]``.
    """
    area_rod, area_cap = params[P_AREA_ROD], params[P_AREA_CAP]
    displacement, window = params[P_DISPLACEMENT], int(params[P_WINDOW])
    velocity = cylinder_velocity_from_rod_speed(measured[M_OMEGA_A], area_rod, displacement)
    index = int(state[S_INDEX])
    velocity_window_ago = state[S_BUFFER + index]
    state[S_BUFFER + index] = velocity
    state[S_INDEX] = (index + 1) % window
    raw = window_derivative(velocity, velocity_window_ago, window, dt)  # p. 68: 10 samples
    acceleration = lowpass_first_order(raw, state[S_ACC_IN], state[S_ACC], params[P_CUTOFF], dt)
    state[S_ACC_IN], state[S_ACC] = raw, acceleration
    pressure = desired_rod_pressure(acceleration, velocity, measured[M_P_B], params[P_MASS],
                                    area_rod, area_cap, params[P_FRICTION])
    pressure = max(pressure, params[P_FLOOR])  # no controller reaches below vapour pressure
    speed_cap = motor_speed_cap(velocity, area_cap, displacement)  # continuity, p. 68
    out[0], out[1] = pressure, speed_cap
    out[2], out[3], out[4] = velocity, acceleration, raw
    out[5], out[6] = pressure, speed_cap
    out[7] = cylinder_force(measured[M_P_A], measured[M_P_B], area_rod, area_cap)
    out[8] = viscous_friction_force(velocity, params[P_FRICTION])


@numba.njit(cache=True)
def pressure_to_flow_step(params, state, measured, out, dt):
    """One 1 ms step of the pressure-to-flow cylinder (kind 2; Figs. 46–47, p. 72–74).

    ``out = [rod speed [rad/s] (port A, speed), cap speed [rad/s] (port B, speed),
    velocity_m_s, position_m, acceleration_m_s2, desired_speed_rod_rad_s,
    desired_speed_cap_rad_s, cylinder_force_n, friction_force_n]``; the friction force is
    the one at the start of the step.
    """
    mass, friction = params[P_MASS], params[P_FRICTION]
    area_rod, area_cap, displacement = params[P_AREA_ROD], params[P_AREA_CAP], params[P_DISPLACEMENT]
    velocity = state[S_VELOCITY]
    force = cylinder_force(measured[M_P_A], measured[M_P_B], area_rod, area_cap)  # p. 72
    velocity_new = velocity_update(velocity, force, mass, friction, dt)  # ẍ integrated
    state[S_POSITION] += 0.5 * dt * (velocity + velocity_new)  # trapezoid: exact for const ẍ
    state[S_VELOCITY] = velocity_new
    speed_rod = motor_speed_rod(velocity_new, area_rod, displacement)
    speed_cap = motor_speed_cap(velocity_new, area_cap, displacement)
    out[0], out[1] = speed_rod, speed_cap
    out[2], out[3], out[4] = velocity_new, state[S_POSITION], (velocity_new - velocity) / dt
    out[5], out[6] = speed_rod, speed_cap
    out[7] = force
    out[8] = viscous_friction_force(velocity, friction)


# ---------------------------------------------------------------------------- descriptions

Mass = quantity("mass", minimum=0.0)
Area = quantity("area", minimum=0.0)
Ratio = quantity("dimensionless", minimum=1.0, strict=False)
Friction = quantity("viscous_friction")
Velocity = quantity("velocity")
Window = quantity("dimensionless", minimum=1.0, strict=False, integer=True)
Cutoff = quantity("frequency", minimum=0.0, strict=False)
Pressure = quantity("pressure")


class CylinderParameters(ParameterModel):
    """Keys of ``infinite_cylinder.toml`` ``[parameters]`` (order matters: areas first)."""

    area_cap: Area
    area_ratio: Ratio
    mass: Mass
    viscous_friction: Friction
    initial_velocity: Velocity


class FlowToPressureParameters(CylinderParameters):
    """Adds ``[flow_to_pressure]``: differentiator window, filter cut-off, pressure floor."""

    differentiator_window: Window
    acceleration_filter_cutoff: Cutoff
    pressure_floor: Pressure


class _InfiniteCylinder(Environment):
    defaults_file = "infinite_cylinder.toml"

    @property
    def area_rod_m2(self) -> float:
        """Rod-side area A_rod = A_cap / ratio [m²]."""
        return self.values["area_cap"] / self.values["area_ratio"]

    @property
    def reflected_inertia_kg_m2(self) -> float:
        """Virtual mass seen on the rod motor's shaft, M·(k_d/A_rod)² [kg·m²].

        The rod motor turns k_d/A_rod radians per metre of stroke, so the virtual mass
        weighs on it like this inertia.  Its ratio to the motor's own inertia is the gain
        of the flow-to-pressure loop (the pressure controller's torque ≈ k_d·p_d feeds the
        shaft's own acceleration back, filtered and delayed); see docs/ENVIRONMENTS.md.
        """
        return self.values["mass"] * (self.displacement_m3_rad / self.area_rod_m2) ** 2

    @property
    def viscous_friction_per_normalized_n(self) -> float:
        """k_f expressed per normalized rod-motor speed [N/normalized] (for the report)."""
        return cylinder_to_per_normalized(self.values["viscous_friction"], area_m2=self.area_rod_m2,
                                          displacement_m3_rad=self.displacement_m3_rad,
                                          nominal_speed_rad_s=self.nominal_speed_rad_s)

    def params_array(self) -> np.ndarray:
        v = self.values
        params = np.zeros(N_PARAMS)
        params[P_MASS], params[P_AREA_ROD], params[P_AREA_CAP] = v["mass"], self.area_rod_m2, v["area_cap"]
        params[P_FRICTION], params[P_DISPLACEMENT] = v["viscous_friction"], self.displacement_m3_rad
        params[P_WINDOW] = v.get("differentiator_window", 1.0)
        params[P_CUTOFF] = v.get("acceleration_filter_cutoff", 0.0)
        params[P_FLOOR] = v.get("pressure_floor", -np.inf)
        return params


class InfiniteCylinderFlowToPressure(_InfiniteCylinder):
    """Infinite cylinder, flow-to-pressure (inverse dynamics; thesis Figs. 42–45, C1–C2)."""

    name = "infinite_cylinder_flow_to_pressure"
    kind = 1
    port_modes = PortModes("pressure", "speed")
    signal_names = ("velocity_m_s", "acceleration_m_s2", "acceleration_raw_m_s2",
                    "desired_pressure_rod_pa", "desired_speed_cap_rad_s", "cylinder_force_n",
                    "friction_force_n")
    sections = ("parameters", "flow_to_pressure")
    schema = FlowToPressureParameters
    step = staticmethod(flow_to_pressure_step)

    def check(self):
        cutoff = self.values["acceleration_filter_cutoff"]
        if cutoff >= 400.0:  # below the 500 Hz Nyquist frequency of the 1 ms step
            return "acceleration_filter_cutoff", f"must be below 400 Hz (1 kHz step), got {cutoff:g} Hz"
        return None

    def initial_state(self) -> np.ndarray:
        window = int(self.values["differentiator_window"])
        state = np.zeros(S_BUFFER + window)
        state[S_BUFFER:] = self.values["initial_velocity"]  # at rest: no spurious start kick
        return state


class InfiniteCylinderPressureToFlow(_InfiniteCylinder):
    """Infinite cylinder, pressure-to-flow (integrating causality; Figs. 46–50, C3–C5)."""

    name = "infinite_cylinder_pressure_to_flow"
    kind = 2
    port_modes = PortModes("speed", "speed")
    signal_names = ("velocity_m_s", "position_m", "acceleration_m_s2", "desired_speed_rod_rad_s",
                    "desired_speed_cap_rad_s", "cylinder_force_n", "friction_force_n")
    sections = ("parameters",)
    schema = CylinderParameters
    step = staticmethod(pressure_to_flow_step)

    def initial_state(self) -> np.ndarray:
        return np.array([self.values["initial_velocity"], 0.0])
