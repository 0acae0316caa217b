"""Actuator sizing after thesis ch. VI: which servo motor on which gear motor for an environment.

- :mod:`.equations`: the ch. VI equations as pure functions (torque from pressure, speed from
  flow, torque from the flow rate of change, the optimal displacement, bandwidths);
- :mod:`.catalogue`: servo motors and gear motors with their datasheet values
  (``reference_data/actuators/``);
- :mod:`.ideal`: an environment's q_max, p_max, q̇_max from the rig's valve driving it
  through an ideal actuator;
- :mod:`.check`: every servo × gear motor combination against the requirements;
- :mod:`.plot` and :mod:`.cli` (``hilqual size``).
"""

from hilqual.sizing.check import Combination, Optimum, SizingInputs, SizingResult, size
from hilqual.sizing.equations import (
    optimal_displacement_m3_rad,
    required_torque_nm,
    speed_from_flow_rad_s,
    torque_from_flow_rate_nm,
    torque_from_pressure_nm,
)

__all__ = [
    "size",
    "SizingInputs",
    "SizingResult",
    "Combination",
    "Optimum",
    "torque_from_pressure_nm",
    "speed_from_flow_rad_s",
    "torque_from_flow_rate_nm",
    "required_torque_nm",
    "optimal_displacement_m3_rad",
]
