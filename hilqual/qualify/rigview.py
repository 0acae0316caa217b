"""What the qualification needs to know of the rig a trace came from, and nothing more.

The measuring layer and the health check read a trace; to judge it they need a few facts of
the rig that recorded it: the available torque (torque-noise shares, saturation), each
pressure sensor's and the speed word's full scale (clipping, and the floors of H1's
limit-cycle check), and -- for the twin only -- its rig file (``rig_parameter`` metrics read
values back, ``emulation`` metrics use the displacement).  :func:`twin_view` derives them
from a rig file; an FMU or a recorded rig gives its own.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

__all__ = ["RigView", "twin_view", "PORT_PRESSURE_COLUMNS", "PRESSURE_SENSOR_COLUMNS",
           "SPEED_SENSOR_COLUMNS", "TORQUE_COMMAND_COLUMNS"]

#: the work-port pressure transducers (docs/CONTRACTS.md)
PORT_PRESSURE_COLUMNS = ("pressure_a_pa", "pressure_b_pa")
#: trace columns read through the rig's pressure transducers (the ports and the supply meter)
PRESSURE_SENSOR_COLUMNS = (*PORT_PRESSURE_COLUMNS, "pressure_upstream_pa")
#: trace columns of the amplifier-reported motor speeds
SPEED_SENSOR_COLUMNS = ("speed_meas_a_rad_s", "speed_meas_b_rad_s")
#: torque commands, checked for saturation
TORQUE_COMMAND_COLUMNS = ("torque_cmd_a_nm", "torque_cmd_b_nm")


@dataclass(frozen=True)
class RigView:
    """The facts of a rig the qualification uses.

    Attributes
    ----------
    name : str
    torque_limit : float or None
        Available motor torque [N*m].
    full_scale : Mapping[str, tuple[float, float]]
        Sensor column -> (full-scale reading, tolerance) [SI]: a reading at least
        ``full scale - tolerance`` is at full scale.
    speed_full_scale : float or None
        Full-scale reading of the motor speeds [rad/s] (the amplifier's speed word).
    pressure_range : float or None
        The pressure transducers' range [Pa]: H1's floors read it for a column whose
        ``full_scale`` the rig does not state (an FMU, recorded runs).
    rig : RigParameters or None
        The twin's rig (None for other rigs).
    provided : frozenset of str or None
        Trace columns the rig provides (None: every column of the contract).
    """

    name: str
    torque_limit: float | None
    full_scale: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    speed_full_scale: float | None = None
    pressure_range: float | None = None
    rig: Any = None
    provided: frozenset | None = None

    def __getitem__(self, dotted_key: str) -> float:
        """A value of the twin's rig file (``"amplifier.torque_limit"``)."""
        if self.rig is None:
            raise KeyError(f"{dotted_key}: this rig has no rig file to read values from")
        return self.rig[dotted_key]


def twin_view(rig) -> RigView:
    """The :class:`RigView` of a twin rig file (:class:`hilqual.rig.RigParameters`).

    Pressure sensors: full scale ``sensors.pressure_full_scale`` with the A/D quantum as
    tolerance.  Speeds: the amplifier's speed word, whose full scale is the nominal speed
    (``motor.nominal_speed``: 16384 counts = 3000 rpm, the SIMODRIVE convention).
    """
    sensors = rig.section("sensors")
    full = (sensors["pressure_full_scale"], sensors["adc_resolution"])
    return RigView(name=rig.name, torque_limit=rig["amplifier.torque_limit"],
                   full_scale={c: full for c in PRESSURE_SENSOR_COLUMNS},
                   speed_full_scale=rig["motor.nominal_speed"],
                   pressure_range=sensors["pressure_full_scale"], rig=rig)
