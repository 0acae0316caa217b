"""The boom of the John Deere 4410 / 47 backhoe (thesis Figs. 51–56, 60; model by M. Kontz).

Signal flow (p. 80, Fig. 52): the two port pressures give the cylinder force; friction
(Fig. 60) is subtracted; the planar geometry turns force into boom torque; with gravity
("all links fully extended", p. 80) and the boom inertia J it gives θ̈, integrated to θ̇ and
θ; the cylinder velocity ẋ = (dL/dθ)·θ̇ times the rod and cap areas gives the two motor speed
references (both ports in SPEED mode).

Geometry (planar, pivot O at the origin, x horizontal, y up; θ = boom angle above the
horizontal).  The cylinder base B is fixed on the swing frame at ``(base_x, base_y)``; the
rod eye E is fixed on the boom at ``(along, normal)`` in boom coordinates, so
``E(θ) = R(θ)·(along, normal)``.  Cylinder length ``L = |E − B|``;
``dL/dθ = (B_x E_y − B_y E_x)/L`` (virtual work), negative over the working range: the
cylinder lengthens as the boom lowers ("an increase in cylinder length corresponds to a
decrease in theta", p. 80).  The moment arm is ``|dL/dθ|``.  With B = (0, 0.20) m and
E = (0.65, 0) m it is 0.199 m at θ = 0.2 rad and 0.100 m at θ = 1.2 rad (Fig. 55: "boom
torque is 20 % / 10 % of cylinder force"), L runs 0.64 → 0.47 m (stroke 0.17 m), and at
1.2 rad the line of force lies 9° off the boom line ("almost parallel", p. 81).  The base
sits above the pivot, the rod points down to the boom, and holding the boom puts the cylinder
in tension: the rod side carries the load (Fig. 54: cap ≈ 0 while lowering).

Friction (Fig. 60): Coulomb + a term proportional to rod pressure (seal pressed harder by the
pressure, p. 88, after ref. [29]) + viscous,
``F_f = (F_c + c_p·max(P_rod, 0))·tanh(ẋ/v_s) + b_v·ẋ``; tanh makes it smooth through zero
velocity (v_s: smoothing velocity).  Its velocity slope is treated implicitly in the θ̇
update (linearly-implicit Euler), so stiff smoothing cannot destabilise the 1 ms step.

End stops at ``angle_min`` / ``angle_max``: rigid and inelastic — θ is clamped to the limit
and θ̇ set to zero if it points outward (the cylinder bottoms out; the oil then compresses
in the rig's hoses, as against a real end of stroke).  No spring-damper, so no stop
stiffness to choose and no stiff mode at 1 ms.

Parameter layout (float64[:]):
 0 inertia J [kg·m²], 1 boom mass m [kg], 2 centre-of-gravity distance L_cg [m],
 3 centre-of-gravity angle offset φ [rad], 4 A_rod [m²], 5 A_cap [m²], 6 k_d [m³/rad],
 7 base x, 8 base y [m], 9 rod eye along, 10 rod eye normal [m], 11 Coulomb F_c [N],
 12 pressure coefficient c_p [N/Pa], 13 viscous b_v [N·s/m], 14 smoothing v_s [m/s],
 15 θ_min, 16 θ_max [rad], 17 gravity g [m/s²].
State: ``[boom_angle_rad, boom_velocity_rad_s]``.
"""

import math

import numba
import numpy as np

from hilqual.units import STANDARD_GRAVITY_M_S2
from hilqual.environments.base import Environment, ParameterModel, PortModes, quantity
from hilqual.environments.cylinder import cylinder_force, motor_speed_cap, motor_speed_rod

__all__ = [
    "rod_eye_position",
    "cylinder_length",
    "cylinder_length_rate",
    "moment_arm",
    "cylinder_friction_force",
    "cylinder_friction_slope",
    "gravity_torque",
    "boom_velocity_update",
    "apply_end_stops",
    "backhoe_boom_step",
    "BackhoeBoom",
]

(P_INERTIA, P_MASS, P_CG_DISTANCE, P_CG_ANGLE, P_AREA_ROD, P_AREA_CAP, P_DISPLACEMENT,
 P_BASE_X, P_BASE_Y, P_EYE_ALONG, P_EYE_NORMAL, P_COULOMB, P_PRESSURE_FRICTION, P_VISCOUS,
 P_SMOOTHING, P_ANGLE_MIN, P_ANGLE_MAX, P_GRAVITY) = range(18)
N_PARAMS = 18
S_ANGLE, S_VELOCITY = 0, 1


@numba.njit(cache=True)
def rod_eye_position(angle, eye_along, eye_normal):
    """Rod-eye mount point E(θ) = R(θ)·(along, normal) [m] for boom angle θ [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return c * eye_along - s * eye_normal, s * eye_along + c * eye_normal


@numba.njit(cache=True)
def cylinder_length(angle, base_x, base_y, eye_along, eye_normal):
    """Pin-to-pin cylinder length L = |E(θ) − B| [m] (Fig. 53 geometry).

    Parameters
    ----------
    angle : float
        Boom angle θ above the horizontal [rad].
    base_x, base_y : float
        Cylinder base mount B relative to the boom pivot [m].
    eye_along, eye_normal : float
        Rod-eye mount on the boom, along and normal to the boom line [m].
    """
    ex, ey = rod_eye_position(angle, eye_along, eye_normal)
    return math.hypot(ex - base_x, ey - base_y)


@numba.njit(cache=True)
def cylinder_length_rate(angle, base_x, base_y, eye_along, eye_normal):
    """dL/dθ [m/rad]: cylinder velocity per boom angular velocity, and torque per force.

    ``dL/dθ = (B_x E_y − B_y E_x) / L`` (dE/dθ = (−E_y, E_x)); by virtual work the boom
    torque of a cylinder force F (positive pushing) is ``F·dL/dθ`` (Fig. 55).
    """
    ex, ey = rod_eye_position(angle, eye_along, eye_normal)
    length = math.hypot(ex - base_x, ey - base_y)
    return (base_x * ey - base_y * ex) / length


@numba.njit(cache=True)
def moment_arm(angle, base_x, base_y, eye_along, eye_normal):
    """Moment arm |dL/dθ| [m] = boom torque / cylinder force (Fig. 55: 0.2 m at 0.2 rad)."""
    return abs(cylinder_length_rate(angle, base_x, base_y, eye_along, eye_normal))


@numba.njit(cache=True)
def cylinder_friction_force(velocity, pressure_rod, coulomb, pressure_coefficient, viscous,
                            smoothing_velocity):
    """Cylinder friction of Fig. 60, opposing the cylinder velocity [N].

    ``F_f = (F_c + c_p·max(P_rod, 0))·tanh(ẋ/v_s) + b_v·ẋ``.

    Parameters
    ----------
    velocity : float
        ẋ [m/s], > 0 extending.
    pressure_rod : float
        Rod-side pressure [Pa] (gauge).
    coulomb : float
        F_c [N].
    pressure_coefficient : float
        c_p [N/Pa]: "a term proportional to rod pressure" (Fig. 60, p. 88).
    viscous : float
        b_v [N·s/m].
    smoothing_velocity : float
        v_s [m/s].
    """
    level = coulomb + pressure_coefficient * max(pressure_rod, 0.0)  # Fig. 60: Coulomb grows with P_rod
    return level * math.tanh(velocity / smoothing_velocity) + viscous * velocity  # + viscous


@numba.njit(cache=True)
def cylinder_friction_slope(velocity, pressure_rod, coulomb, pressure_coefficient, viscous,
                            smoothing_velocity):
    """∂F_f/∂ẋ of :func:`cylinder_friction_force` [N·s/m] (≥ 0 for non-negative inputs)."""
    level = coulomb + pressure_coefficient * max(pressure_rod, 0.0)
    t = math.tanh(velocity / smoothing_velocity)
    return level * (1.0 - t * t) / smoothing_velocity + viscous


@numba.njit(cache=True)
def gravity_torque(angle, mass, cg_distance, cg_angle, gravity):
    """Gravity torque on the boom, all links extended (p. 80) [N·m], positive raising.

    ``τ_g = −m·g·L_cg·cos(θ + φ)``: largest near the horizontal (p. 81: "the increase in
    leverage gravity has as the boom nears a horizontal position").
    """
    return -mass * gravity * cg_distance * math.cos(angle + cg_angle)


@numba.njit(cache=True)
def boom_velocity_update(velocity, torque, inertia, damping, dt):
    """Boom angular velocity after one step [rad/s] (linearly-implicit Euler).

    ``θ̇₁ = θ̇₀ + dt·τ(θ̇₀) / (J + dt·c)`` where c = −∂τ/∂θ̇ ≥ 0 is the friction damping
    [N·m·s/rad]; the implicit treatment keeps stiff friction smoothing stable.
    """
    return velocity + dt * torque / (inertia + dt * max(damping, 0.0))


@numba.njit(cache=True)
def apply_end_stops(angle, velocity, angle_min, angle_max):
    """Rigid, inelastic end stops: ``(θ, θ̇, flag)``, flag −1 lower, +1 upper, 0 free."""
    if angle <= angle_min:
        return angle_min, max(velocity, 0.0), -1.0
    if angle >= angle_max:
        return angle_max, min(velocity, 0.0), 1.0
    return angle, velocity, 0.0


@numba.njit(cache=True)
def backhoe_boom_step(params, state, measured, out, dt):
    """One 1 ms step of the backhoe boom (kind 3; Figs. 51–52).

    ``out = [rod speed, cap speed [rad/s] (both SPEED), boom_angle_rad, boom_velocity_rad_s,
    velocity_m_s, cylinder_length_m, moment_arm_m, cylinder_force_n, friction_force_n,
    gravity_torque_nm, boom_torque_nm, desired_speed_rod_rad_s, desired_speed_cap_rad_s,
    end_stop_flag]``; forces and torques are those of the start of the step, angle and
    velocities those at its end.
    """
    angle, velocity = state[S_ANGLE], state[S_VELOCITY]
    bx, by, ea, en = params[P_BASE_X], params[P_BASE_Y], params[P_EYE_ALONG], params[P_EYE_NORMAL]
    area_rod, area_cap, displacement = params[P_AREA_ROD], params[P_AREA_CAP], params[P_DISPLACEMENT]
    rate = cylinder_length_rate(angle, bx, by, ea, en)
    pressure_rod = measured[0]
    force = cylinder_force(pressure_rod, measured[1], area_rod, area_cap)  # pressure difference
    friction = cylinder_friction_force(rate * velocity, pressure_rod, params[P_COULOMB],
                                       params[P_PRESSURE_FRICTION], params[P_VISCOUS],
                                       params[P_SMOOTHING])
    slope = cylinder_friction_slope(rate * velocity, pressure_rod, params[P_COULOMB],
                                    params[P_PRESSURE_FRICTION], params[P_VISCOUS],
                                    params[P_SMOOTHING])
    torque = (force - friction) * rate  # Fig. 52: boom torque from geometry
    gravity = gravity_torque(angle, params[P_MASS], params[P_CG_DISTANCE], params[P_CG_ANGLE],
                             params[P_GRAVITY])
    velocity = boom_velocity_update(velocity, torque + gravity, params[P_INERTIA],
                                    slope * rate * rate, dt)
    angle, velocity, flag = apply_end_stops(angle + dt * velocity, velocity,
                                            params[P_ANGLE_MIN], params[P_ANGLE_MAX])
    state[S_ANGLE], state[S_VELOCITY] = angle, velocity
    rate_new = cylinder_length_rate(angle, bx, by, ea, en)
    cylinder_velocity = rate_new * velocity  # ẋ = (dL/dθ)·θ̇
    speed_rod = motor_speed_rod(cylinder_velocity, area_rod, displacement)
    speed_cap = motor_speed_cap(cylinder_velocity, area_cap, displacement)
    out[0], out[1] = speed_rod, speed_cap
    out[2], out[3], out[4] = angle, velocity, cylinder_velocity
    out[5] = cylinder_length(angle, bx, by, ea, en)
    out[6] = abs(rate_new)
    out[7], out[8], out[9], out[10] = force, friction, gravity, torque
    out[11], out[12], out[13] = speed_rod, speed_cap, flag


# ---------------------------------------------------------------------------- description

Area = quantity("area", minimum=0.0)
Ratio = quantity("dimensionless", minimum=1.0, strict=False)
Inertia = quantity("inertia", minimum=0.0)
NonNegativeMass = quantity("mass", minimum=0.0, strict=False)
NonNegativeLength = quantity("length", minimum=0.0, strict=False)
Length = quantity("length")
Angle = quantity("angle")
NonNegativeForce = quantity("force", minimum=0.0, strict=False)
PressureCoefficient = quantity("force_per_pressure", minimum=0.0, strict=False)
Viscous = quantity("viscous_friction", minimum=0.0, strict=False)
SmoothingVelocity = quantity("velocity", minimum=0.0)


class BackhoeParameters(ParameterModel):
    """Keys of ``backhoe_4410.toml`` ``[parameters]`` (areas first: friction may need them)."""

    area_cap: Area
    area_ratio: Ratio
    inertia: Inertia
    boom_mass: NonNegativeMass
    cg_distance: NonNegativeLength
    cg_angle: Angle
    base_mount_x: Length
    base_mount_y: Length
    rod_eye_along: Length
    rod_eye_normal: Length
    coulomb_friction: NonNegativeForce
    pressure_friction: PressureCoefficient
    viscous_friction: Viscous
    friction_smoothing_velocity: SmoothingVelocity
    angle_min: Angle
    angle_max: Angle
    initial_angle: Angle


class BackhoeBoom(Environment):
    """Backhoe boom, pressure-to-flow (thesis Figs. 51–62; B1–B6)."""

    name = "backhoe_boom"
    kind = 3
    port_modes = PortModes("speed", "speed")
    signal_names = ("boom_angle_rad", "boom_velocity_rad_s", "velocity_m_s", "cylinder_length_m",
                    "moment_arm_m", "cylinder_force_n", "friction_force_n", "gravity_torque_nm",
                    "boom_torque_nm", "desired_speed_rod_rad_s", "desired_speed_cap_rad_s",
                    "end_stop_flag")
    defaults_file = "backhoe_4410.toml"
    sections = ("parameters",)
    schema = BackhoeParameters
    step = staticmethod(backhoe_boom_step)

    @property
    def area_rod_m2(self) -> float:
        """Rod-side area A_rod = A_cap / ratio [m²]."""
        return self.values["area_cap"] / self.values["area_ratio"]

    def check(self):
        v = self.values
        if not v["angle_min"] < v["angle_max"]:
            return "angle_max", (f"must be above angle_min ({v['angle_min']:g} rad), "
                                 f"got {v['angle_max']:g} rad")
        if not v["angle_min"] <= v["initial_angle"] <= v["angle_max"]:
            return "initial_angle", (f"start angle {v['initial_angle']:g} rad is outside the "
                                     f"limits [{v['angle_min']:g}, {v['angle_max']:g}] rad")
        geometry = (v["base_mount_x"], v["base_mount_y"], v["rod_eye_along"], v["rod_eye_normal"])
        for angle in np.linspace(v["angle_min"], v["angle_max"], 21):
            if cylinder_length(angle, *geometry) <= 1e-3:
                return "rod_eye_along", f"cylinder length vanishes at {angle:.3f} rad"
            if cylinder_length_rate(angle, *geometry) >= 0.0:
                return "base_mount_y", (f"extension must lower the boom (dL/dθ < 0); "
                                        f"dL/dθ ≥ 0 at {angle:.3f} rad")
        return None

    def params_array(self) -> np.ndarray:
        from hilqual import citations

        citations.register("Kontz2005")  # the boom model (thesis Fig. 52)
        v = self.values
        params = np.zeros(N_PARAMS)
        params[P_INERTIA], params[P_MASS] = v["inertia"], v["boom_mass"]
        params[P_CG_DISTANCE], params[P_CG_ANGLE] = v["cg_distance"], v["cg_angle"]
        params[P_AREA_ROD], params[P_AREA_CAP] = self.area_rod_m2, v["area_cap"]
        params[P_DISPLACEMENT] = self.displacement_m3_rad
        params[P_BASE_X], params[P_BASE_Y] = v["base_mount_x"], v["base_mount_y"]
        params[P_EYE_ALONG], params[P_EYE_NORMAL] = v["rod_eye_along"], v["rod_eye_normal"]
        params[P_COULOMB], params[P_PRESSURE_FRICTION] = v["coulomb_friction"], v["pressure_friction"]
        params[P_VISCOUS], params[P_SMOOTHING] = v["viscous_friction"], v["friction_smoothing_velocity"]
        params[P_ANGLE_MIN], params[P_ANGLE_MAX] = v["angle_min"], v["angle_max"]
        params[P_GRAVITY] = STANDARD_GRAVITY_M_S2
        return params

    def initial_state(self) -> np.ndarray:
        return np.array([self.values["initial_angle"], 0.0])

    def initial_port_pressures(self) -> tuple[float, float]:
        """The rod pressure that holds the boom at its initial angle, the cap at zero [Pa]."""
        return self.holding_pressure_rod_pa(self.values["initial_angle"]), 0.0

    def holding_pressure_rod_pa(self, angle: float) -> float:
        """Rod pressure that holds the boom still at ``angle`` with the cap at 0 [Pa].

        ``P_rod = m g L_cg cos(θ + φ) / (|dL/dθ| · A_rod)`` (gravity torque / moment arm).
        """
        v = self.values
        arm = moment_arm(angle, v["base_mount_x"], v["base_mount_y"], v["rod_eye_along"],
                         v["rod_eye_normal"])
        torque = -gravity_torque(angle, v["boom_mass"], v["cg_distance"], v["cg_angle"],
                                 STANDARD_GRAVITY_M_S2)
        return torque / (arm * self.area_rod_m2)
