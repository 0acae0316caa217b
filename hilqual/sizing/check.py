"""Ch. VI's requirements against the actuator catalogue: one verdict per servo × gear motor.

:func:`size` takes an environment's q_max, p_max, q̇_max (and its natural frequency when
known) and, for every combination of a servo motor and a gear motor of the catalogue,
computes with :mod:`hilqual.sizing.equations`:

- torque: required ``p_max·k_d + (J·q̇_max + b·q_max)/k_d`` against the servo's rated
  (continuous) torque -- the thesis rig's torque limit is its motor's nominal torque
  (rig file ``amplifier.torque_limit``, R1);
- speed: required ``q_max/k_d`` against the servo's rated speed and the gear motor's
  maximum speed when the catalogue gives one;
- pressure: p_max against the gear motor's maximum pressure when the catalogue gives one;
- bandwidth: required (:func:`~hilqual.sizing.equations.required_bandwidth_hz`) against
  ``min(loop bandwidth, torque-limited bandwidth)``.

J is the servo rotor + the coupling + the gear motor (its datasheet inertia, or else
scaled in proportion to displacement from the reference unit).  For each servo motor it also
gives the optimal displacement and the torque there.  SI inside; the CLI converts at the
edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from hilqual.sizing import equations as eq
from hilqual.sizing.catalogue import GearMotor, ServoMotor

__all__ = ["SizingInputs", "Combination", "Optimum", "SizingResult", "size",
           "check_combination", "optimum_for"]


@dataclass(frozen=True)
class SizingInputs:
    """What an environment asks and what the emulator's design fixes (SI).

    Attributes
    ----------
    flow_max_m3_s : float  q_max [m³/s], > 0
    pressure_max_pa : float  p_max [Pa], > 0
    flow_rate_max_m3_s2 : float  q̇_max [m³/s²], ≥ 0
    natural_frequency_hz : float or None  the environment's natural frequency [Hz]
    coupling_inertia_kg_m2 : float  the shaft coupling [kg·m²] (thesis rig: appendix p. 101)
    viscous_friction_n_m_s_rad : float  b of the unit [N·m·s/rad]
    loop_bandwidth_hz : float  small-signal speed-loop bandwidth of the controller [Hz]
    gear_inertia_per_displacement : float  j = J_ref/k_ref [kg·m²/(m³/rad)] for gear motors
        without a datasheet inertia (:func:`~hilqual.sizing.equations.scaled_gear_motor_inertia_kg_m2`)
    """

    flow_max_m3_s: float
    pressure_max_pa: float
    flow_rate_max_m3_s2: float
    natural_frequency_hz: float | None
    coupling_inertia_kg_m2: float
    viscous_friction_n_m_s_rad: float
    loop_bandwidth_hz: float
    gear_inertia_per_displacement: float

    @property
    def required_bandwidth_hz(self) -> float:
        """[Hz], :func:`~hilqual.sizing.equations.required_bandwidth_hz`."""
        return eq.required_bandwidth_hz(self.flow_rate_max_m3_s2, self.flow_max_m3_s,
                                        self.natural_frequency_hz)

    @property
    def flow_amplitude_m3_s(self) -> float:
        """Amplitude of the flow sine at the required bandwidth with slope q̇_max [m³/s]
        (q_max when the bandwidth comes from q̇_max itself)."""
        f = self.required_bandwidth_hz
        if f <= 0.0:
            return self.flow_max_m3_s
        return min(self.flow_max_m3_s, self.flow_rate_max_m3_s2 / (2.0 * math.pi * f))


@dataclass(frozen=True)
class Combination:
    """The verdict for one servo motor on one gear motor (SI values)."""

    servo_motor: str
    gear_motor: str
    displacement_m3_rad: float
    inertia_kg_m2: float
    gear_inertia_from: str  # "datasheet" | "scaled"
    torque_from_pressure_nm: float
    torque_from_flow_rate_nm: float
    torque_required_nm: float
    torque_available_nm: float
    speed_required_rad_s: float
    speed_available_rad_s: float
    pressure_required_pa: float
    pressure_available_pa: float | None
    bandwidth_required_hz: float
    bandwidth_available_hz: float
    bandwidth_torque_limited_hz: float
    checks: dict = field(default_factory=dict)  # name -> True/False/None (not rated)
    reasons: tuple[str, ...] = ()

    @property
    def passes(self) -> bool:
        """Every check that could be made passed."""
        return all(v is not False for v in self.checks.values())


@dataclass(frozen=True)
class Optimum:
    """The displacement minimising the required torque for one servo motor (SI)."""

    servo_motor: str
    displacement_m3_rad: float
    torque_required_nm: float
    torque_available_nm: float
    speed_required_rad_s: float
    speed_available_rad_s: float


@dataclass(frozen=True)
class SizingResult:
    inputs: SizingInputs
    combinations: tuple[Combination, ...]
    optima: tuple[Optimum, ...]

    @property
    def any_passes(self) -> bool:
        return any(c.passes for c in self.combinations)


def _gear_inertia(gear: GearMotor, inputs: SizingInputs) -> tuple[float, str]:
    if gear.inertia is not None:
        return gear.inertia.si, "datasheet"
    return inputs.gear_inertia_per_displacement * gear.displacement.si, "scaled"


def check_combination(servo: ServoMotor, gear: GearMotor, inputs: SizingInputs) -> Combination:
    """The four checks of the module docstring for ``servo`` on ``gear``."""
    k_d = gear.displacement.si
    gear_inertia, gear_from = _gear_inertia(gear, inputs)
    inertia = eq.shaft_inertia_kg_m2(servo.rotor_inertia.si, inputs.coupling_inertia_kg_m2,
                                     gear_inertia)
    p, q, qdot, b = (inputs.pressure_max_pa, inputs.flow_max_m3_s, inputs.flow_rate_max_m3_s2,
                     inputs.viscous_friction_n_m_s_rad)
    t_p = eq.torque_from_pressure_nm(p, k_d)
    t_q = eq.torque_from_flow_rate_nm(qdot, q, inertia, b, k_d)
    t_avail = servo.rated_torque.si
    speed = eq.speed_from_flow_rad_s(q, k_d)
    speed_avail = servo.rated_speed.si
    if gear.max_speed is not None:
        speed_avail = min(speed_avail, gear.max_speed.si)
    f_req = inputs.required_bandwidth_hz
    f_torque = eq.torque_limited_bandwidth_hz(t_avail, p, q, inputs.flow_amplitude_m3_s,
                                              inertia, b, k_d)
    f_avail = min(inputs.loop_bandwidth_hz, f_torque)
    p_avail = None if gear.max_pressure is None else gear.max_pressure.si
    checks = {
        "torque": t_p + t_q <= t_avail,
        "speed": speed <= speed_avail,
        "pressure": None if p_avail is None else p <= p_avail,
        "bandwidth": f_req <= f_avail,
    }
    reasons = _reasons(checks, t_p + t_q, t_avail, speed, speed_avail, p, p_avail, f_req,
                       f_avail, inputs.loop_bandwidth_hz, gear_from)
    return Combination(servo.id, gear.id, k_d, inertia, gear_from, t_p, t_q, t_p + t_q, t_avail,
                       speed, speed_avail, p, p_avail, f_req, f_avail, f_torque, checks, reasons)


def _reasons(checks, torque, torque_avail, speed, speed_avail, p, p_avail, f_req, f_avail,
             f_loop, gear_from) -> tuple[str, ...]:
    rpm = 60.0 / (2.0 * math.pi)
    out = []
    if checks["torque"] is False:
        out.append(f"torque: needs {torque:.3g} N·m, the servo motor gives {torque_avail:.3g}")
    if checks["speed"] is False:
        out.append(f"speed: needs {speed * rpm:.4g} rpm, at most {speed_avail * rpm:.4g}")
    if checks["pressure"] is False:
        out.append(f"pressure: needs {p / 1e5:.4g} bar, the gear motor is rated {p_avail / 1e5:.4g}")
    if checks["pressure"] is None:
        out.append("pressure: no rating in the catalogue, not checked")
    if checks["bandwidth"] is False:
        limit = "the speed loop" if f_avail >= f_loop else "the torque left after p_max"
        out.append(f"bandwidth: needs {f_req:.3g} Hz, {limit} gives {f_avail:.3g}")
    if gear_from == "scaled":
        out.append("gear motor inertia: scaled from the reference unit (no datasheet value)")
    return tuple(out)


def optimum_for(servo: ServoMotor, inputs: SizingInputs) -> Optimum:
    """The optimal displacement for ``servo`` (rotor + coupling fixed, gear motor scaled)."""
    fixed = servo.rotor_inertia.si + inputs.coupling_inertia_kg_m2
    args = (inputs.pressure_max_pa, inputs.flow_max_m3_s, inputs.flow_rate_max_m3_s2, fixed,
            inputs.viscous_friction_n_m_s_rad)
    k_opt = eq.optimal_displacement_m3_rad(*args)
    torque = eq.minimum_required_torque_nm(*args, inputs.gear_inertia_per_displacement)
    speed = eq.speed_from_flow_rad_s(inputs.flow_max_m3_s, k_opt) if k_opt > 0 else math.inf
    return Optimum(servo.id, k_opt, torque, servo.rated_torque.si, speed, servo.rated_speed.si)


def size(inputs: SizingInputs, servo_motors, gear_motors) -> SizingResult:
    """Every servo × gear motor combination (servo order, then gear order) and the optima."""
    combinations = tuple(check_combination(s, g, inputs) for s in servo_motors
                         for g in gear_motors)
    return SizingResult(inputs, combinations, tuple(optimum_for(s, inputs) for s in servo_motors))
