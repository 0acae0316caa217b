"""The sizing equations of thesis ch. VI: what an environment asks of a motor pair unit.

Driscoll (2005), ch. VI, pp. 96-97 (pages counted from the printed 95 and 99): "If a given
emulation environment is known, a few defining parameters can to a large extent be used to specify
motor and controller requirements.  Those parameters include maximum flow (q_max), maximum
pressure (p_max), and maximum delta flow (q̇_max), which can be derived from the required
bandwidth of the environment."  With the displacement k_d of the gear motor (Q = k_d·θ̇,
torque = k_d·p):

- torque from pressure            ``T_p = p_max·k_d``
- speed from flow                 ``θ̇_max = q_max/k_d``
- acceleration from flow rate     ``θ̈_max = q̇_max/k_d``
- torque from the flow rate       ``T_q̇ = (J·q̇_max + b·q_max)/k_d`` ("a simple linear motor
  model", J the inertia on the shaft, b its viscous friction)

"by making k_d smaller, a corresponding smaller torque is required for a given maximum
pressure, but this has the effect of increasing the torque necessary to achieve a given
change in flow.  While an optimum value can be found ..." -- found here in closed form
(:func:`optimal_displacement_m3_rad`).

Choices the thesis leaves open, made here:

- **Worst combination = the sum** ``T = T_p + T_q̇``.  Ch. VI does not say how the two
  combine; its own linear motor model ``τ = k_d·p − J·θ̈ − b·θ̇`` (the shaft equation of the
  rig, :mod:`hilqual.rig.plant`) holds all terms at once, and nothing stops an environment
  from asking for its largest flow change while at its largest pressure, so the sum is the
  bound that holds for every trace.  (The larger-of-the-two combination has the same optimal
  k_d and half the minimum torque; see :func:`optimal_displacement_m3_rad`.)
- **The inertia on the shaft** is "the combination of the coupling, electric motor, and
  hydraulic motor's inertia" (p. 97; values in the appendix, p. 101).  How a gear motor's
  inertia grows with its displacement the thesis does not say.  Assumed here: within one
  frame size an external gear unit's displacement is set by its gear width at a fixed gear
  diameter, and so is the inertia of its gears, so ``J_gear ∝ k_d``
  (:func:`scaled_gear_motor_inertia_kg_m2`), anchored at the thesis's SNM2/95
  (35e-6 kg·m² at 0.58 in³/rev).  On the thesis rig the gear motor is 0.3 % of the shaft
  inertia, so this assumption moves no result by more than that.
- **Bandwidth.**  ``q̇_max`` "can be derived from the required bandwidth": a flow sine of
  amplitude q_max at f has ``q̇_max = 2π·f·q_max``, so ``f = q̇_max/(2π·q_max)``; the
  environment's natural frequency is a requirement of its own (K3, thesis ch. III and
  ch. VI p. 94: "most hydraulic systems have a natural frequency less than 10 Hz, so this
  bandwidth may be adequate").  The available bandwidth is the smaller of the speed loop's small-signal
  bandwidth (11 Hz on the thesis rig, appendix p. 101; set by the amplifier's timing, not by
  the motor) and the torque-limited frequency of :func:`torque_limited_bandwidth_hz`.

SI throughout: pressures [Pa], flows [m³/s], flow rates of change [m³/s²], displacements
[m³/rad], speeds [rad/s], torques [N·m], inertias [kg·m²], viscous friction [N·m·s/rad].
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "torque_from_pressure_nm",
    "speed_from_flow_rad_s",
    "acceleration_from_flow_rate_rad_s2",
    "shaft_inertia_kg_m2",
    "scaled_gear_motor_inertia_kg_m2",
    "torque_from_flow_rate_nm",
    "required_torque_nm",
    "optimal_displacement_m3_rad",
    "minimum_required_torque_nm",
    "bandwidth_from_flow_rate_hz",
    "required_bandwidth_hz",
    "torque_limited_bandwidth_hz",
    "shaft_torque_history_nm",
]


def torque_from_pressure_nm(pressure_max_pa, displacement_m3_rad):
    """Torque that holds the largest pressure, ``p_max·k_d`` [N·m] (ch. VI, p. 96).

    Parameters
    ----------
    pressure_max_pa : float or array  [Pa]
    displacement_m3_rad : float or array  k_d [m³/rad]
    """
    return pressure_max_pa * displacement_m3_rad


def speed_from_flow_rad_s(flow_max_m3_s, displacement_m3_rad):
    """Shaft speed that passes the largest flow, ``q_max/k_d`` [rad/s] (ch. VI, p. 96).

    Parameters
    ----------
    flow_max_m3_s : float or array  [m³/s]
    displacement_m3_rad : float or array  k_d [m³/rad]
    """
    return flow_max_m3_s / displacement_m3_rad


def acceleration_from_flow_rate_rad_s2(flow_rate_max_m3_s2, displacement_m3_rad):
    """Shaft acceleration of the largest flow change, ``q̇_max/k_d`` [rad/s²] (ch. VI, p. 96).

    Parameters
    ----------
    flow_rate_max_m3_s2 : float or array  q̇_max [m³/s²]
    displacement_m3_rad : float or array  k_d [m³/rad]
    """
    return flow_rate_max_m3_s2 / displacement_m3_rad


def shaft_inertia_kg_m2(rotor_inertia_kg_m2, coupling_inertia_kg_m2, gear_motor_inertia_kg_m2):
    """Inertia on the shaft: servo rotor + coupling + gear motor [kg·m²] (ch. VI, p. 97).

    "the inertia will be the combination of the coupling, electric motor, and hydraulic
    motor's inertia, which can be substantially higher than that of the motor alone";
    the thesis rig's values are in the appendix (p. 101).  All three [kg·m²].
    """
    return rotor_inertia_kg_m2 + coupling_inertia_kg_m2 + gear_motor_inertia_kg_m2


def scaled_gear_motor_inertia_kg_m2(displacement_m3_rad, reference_displacement_m3_rad,
                                    reference_inertia_kg_m2):
    """Gear motor inertia at another displacement of the same frame, ``J_ref·k_d/k_ref``
    [kg·m²].

    An assumption (the thesis gives one gear motor, appendix p. 101): the gear width sets
    the displacement at a fixed gear diameter, and the gears' inertia grows with the width.

    Parameters
    ----------
    displacement_m3_rad : float or array  k_d [m³/rad]
    reference_displacement_m3_rad : float  k_ref [m³/rad] of the reference unit
    reference_inertia_kg_m2 : float  J_ref [kg·m²] of the reference unit
    """
    return reference_inertia_kg_m2 * displacement_m3_rad / reference_displacement_m3_rad


def torque_from_flow_rate_nm(flow_rate_max_m3_s2, flow_max_m3_s, inertia_kg_m2,
                             viscous_friction_n_m_s_rad, displacement_m3_rad):
    """Torque of the largest flow change, ``(J·q̇_max + b·q_max)/k_d`` [N·m] (ch. VI, p. 96).

    Parameters
    ----------
    flow_rate_max_m3_s2 : float or array  q̇_max [m³/s²]
    flow_max_m3_s : float or array  q_max [m³/s]
    inertia_kg_m2 : float or array  J, everything on the shaft [kg·m²]
    viscous_friction_n_m_s_rad : float  b [N·m·s/rad]
    displacement_m3_rad : float or array  k_d [m³/rad]
    """
    return (inertia_kg_m2 * flow_rate_max_m3_s2
            + viscous_friction_n_m_s_rad * flow_max_m3_s) / displacement_m3_rad


def required_torque_nm(pressure_max_pa, flow_max_m3_s, flow_rate_max_m3_s2, inertia_kg_m2,
                       viscous_friction_n_m_s_rad, displacement_m3_rad):
    """Worst-case torque ``p_max·k_d + (J·q̇_max + b·q_max)/k_d`` [N·m] (ch. VI, p. 96).

    The sum of :func:`torque_from_pressure_nm` and :func:`torque_from_flow_rate_nm` (the
    module docstring says why the sum).  Units as those two functions.
    """
    return (torque_from_pressure_nm(pressure_max_pa, displacement_m3_rad)
            + torque_from_flow_rate_nm(flow_rate_max_m3_s2, flow_max_m3_s, inertia_kg_m2,
                                       viscous_friction_n_m_s_rad, displacement_m3_rad))


def optimal_displacement_m3_rad(pressure_max_pa, flow_max_m3_s, flow_rate_max_m3_s2,
                                fixed_inertia_kg_m2, viscous_friction_n_m_s_rad):
    """The displacement that minimises :func:`required_torque_nm` [m³/rad] (ch. VI, p. 97).

    With ``J = J_0 + j·k_d`` (J_0 the servo rotor and coupling, j·k_d the gear motor of
    :func:`scaled_gear_motor_inertia_kg_m2`) the required torque is
    ``T(k) = p·k + c/k + j·q̇`` with ``c = J_0·q̇ + b·q``; the gear motor's share ``j·q̇``
    does not depend on k, and ``dT/dk = p − c/k² = 0`` gives

        ``k* = √(c/p) = √((J_0·q̇_max + b·q_max)/p_max)``,   T(k*) = 2√(p·c) + j·q̇.

    k* is also where the pressure torque equals the part of the flow-rate torque that falls
    with k (p·k = c/k), so the larger-of-the-two combination has the same optimum.

    Parameters
    ----------
    pressure_max_pa : float  p_max > 0 [Pa]
    flow_max_m3_s : float  q_max [m³/s]
    flow_rate_max_m3_s2 : float  q̇_max [m³/s²]
    fixed_inertia_kg_m2 : float  J_0: rotor + coupling [kg·m²]
    viscous_friction_n_m_s_rad : float  b [N·m·s/rad]

    Returns
    -------
    float
        k* [m³/rad]; 0 when c = 0 (no flow change and no friction: the smaller the better).
    """
    c = fixed_inertia_kg_m2 * flow_rate_max_m3_s2 + viscous_friction_n_m_s_rad * flow_max_m3_s
    return math.sqrt(c / pressure_max_pa)


def minimum_required_torque_nm(pressure_max_pa, flow_max_m3_s, flow_rate_max_m3_s2,
                               fixed_inertia_kg_m2, viscous_friction_n_m_s_rad,
                               gear_inertia_per_displacement=0.0):
    """Required torque at the optimal displacement, ``2√(p·c) + j·q̇`` [N·m] (ch. VI, p. 97).

    Parameters as :func:`optimal_displacement_m3_rad`, plus
    ``gear_inertia_per_displacement`` j [kg·m²/(m³/rad)]: the gear motor's inertia per
    displacement (0: a gear motor of no inertia).
    """
    c = fixed_inertia_kg_m2 * flow_rate_max_m3_s2 + viscous_friction_n_m_s_rad * flow_max_m3_s
    return 2.0 * math.sqrt(pressure_max_pa * c) + gear_inertia_per_displacement * flow_rate_max_m3_s2


def bandwidth_from_flow_rate_hz(flow_rate_max_m3_s2, flow_max_m3_s):
    """Frequency of a flow sine of amplitude q_max whose steepest slope is q̇_max [Hz].

    ``q = q_max·sin(2πft)`` has ``q̇_max = 2π·f·q_max`` (ch. VI, p. 96: q̇_max "can be
    derived from the required bandwidth of the environment"), so ``f = q̇_max/(2π·q_max)``.

    Parameters
    ----------
    flow_rate_max_m3_s2 : float  q̇_max [m³/s²]
    flow_max_m3_s : float  q_max > 0 [m³/s]
    """
    return flow_rate_max_m3_s2 / (2.0 * math.pi * flow_max_m3_s)


def required_bandwidth_hz(flow_rate_max_m3_s2, flow_max_m3_s, natural_frequency_hz=None):
    """Bandwidth the emulator must have for this environment [Hz].

    The larger of :func:`bandwidth_from_flow_rate_hz` (ch. VI, p. 96) and the environment's
    natural frequency (K3, thesis ch. III and ch. VI p. 94: the emulator must follow a hydraulic
    system's natural frequency, "less than 10 Hz" for most).

    Parameters
    ----------
    flow_rate_max_m3_s2 : float  q̇_max [m³/s²]
    flow_max_m3_s : float  q_max > 0 [m³/s]
    natural_frequency_hz : float, optional  [Hz]; None when unknown
    """
    from_flow_rate = bandwidth_from_flow_rate_hz(flow_rate_max_m3_s2, flow_max_m3_s)
    return max(from_flow_rate, natural_frequency_hz or 0.0)


def torque_limited_bandwidth_hz(available_torque_nm, pressure_max_pa, flow_max_m3_s,
                                flow_amplitude_m3_s, inertia_kg_m2, viscous_friction_n_m_s_rad,
                                displacement_m3_rad):
    """Highest frequency of a flow sine the unit follows while holding p_max [Hz].

    The torque left after the pressure and friction, ``T − p_max·k_d − b·q_max/k_d``,
    accelerates the shaft through a flow sine of amplitude q_a at f, which needs
    ``J·2πf·q_a/k_d`` (ch. VI's linear motor model, p. 96), so

        ``f_T = (T − p_max·k_d − b·q_max/k_d)·k_d / (2π·J·q_a)``.

    With ``q_a = q̇_max/(2π·f_req)``, ``f_T ≥ f_req`` is exactly the torque check
    ``T ≥`` :func:`required_torque_nm`: this is that check in frequency terms.

    Parameters
    ----------
    available_torque_nm : float  T [N·m]
    pressure_max_pa : float  [Pa]
    flow_max_m3_s : float  [m³/s]
    flow_amplitude_m3_s : float  q_a [m³/s] of the oscillation
    inertia_kg_m2 : float  J [kg·m²]
    viscous_friction_n_m_s_rad : float  b [N·m·s/rad]
    displacement_m3_rad : float  k_d [m³/rad]

    Returns
    -------
    float
        f_T [Hz]: 0 when the torque does not even hold p_max; inf when q_a = 0 and it does.
    """
    margin = (available_torque_nm - torque_from_pressure_nm(pressure_max_pa, displacement_m3_rad)
              - viscous_friction_n_m_s_rad * flow_max_m3_s / displacement_m3_rad)
    if margin < 0.0:
        return 0.0
    if flow_amplitude_m3_s <= 0.0:
        return math.inf
    return margin * displacement_m3_rad / (2.0 * math.pi * inertia_kg_m2 * flow_amplitude_m3_s)


def shaft_torque_history_nm(pressure_pa, flow_m3_s, flow_rate_m3_s2, inertia_kg_m2,
                            viscous_friction_n_m_s_rad, displacement_m3_rad):
    """Electric torque an ideal unit needs along a trace, ``k_d·p − (J·q̇ + b·q)/k_d`` [N·m].

    The rig's shaft equation (:mod:`hilqual.rig.plant`, ch. VI's linear motor model without
    Coulomb friction) solved for the torque τ with ``θ̇ = q/k_d``: q is the flow the unit
    absorbs from its hose (docs/CONTRACTS.md: ω > 0 absorbs).  Its largest magnitude is at
    most :func:`required_torque_nm` of the trace's maxima -- less when they do not coincide.

    Parameters
    ----------
    pressure_pa, flow_m3_s, flow_rate_m3_s2 : arrays  [Pa], [m³/s], [m³/s²]
    inertia_kg_m2, viscous_friction_n_m_s_rad, displacement_m3_rad : float
        J [kg·m²], b [N·m·s/rad], k_d [m³/rad]
    """
    pressure, flow, rate = (np.asarray(a, dtype=float) for a in (pressure_pa, flow_m3_s,
                                                                 flow_rate_m3_s2))
    return (displacement_m3_rad * pressure
            - (inertia_kg_m2 * rate + viscous_friction_n_m_s_rad * flow) / displacement_m3_rad)
