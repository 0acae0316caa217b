"""What the qualification needs to know of the rig a trace came from, and nothing more.

The measuring layer and the health check read a trace; to judge it they need a few facts of
the rig that recorded it: the available torque (torque-noise shares, saturation), each
pressure sensor's full scale (clipping) and noise (a decayed oscillation is one below the
sensor noise), and -- for the twin only -- its rig file (``rig_parameter`` metrics read
values back, ``emulation`` metrics use the displacement).  :func:`twin_view` derives them
from a rig file; an FMU or a recorded rig gives its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

__all__ = ["RigView", "twin_view", "PORT_PRESSURE_COLUMNS", "PRESSURE_SENSOR_COLUMNS", "SPEED_SENSOR_COLUMNS",
           "TORQUE_COMMAND_COLUMNS", "NOISE_ENVELOPE_SIGMAS"]

#: the work-port pressure transducers (docs/CONTRACTS.md)
PORT_PRESSURE_COLUMNS = ("pressure_a_pa", "pressure_b_pa")
#: trace columns read through the rig's pressure transducers (the ports and the supply meter)
PRESSURE_SENSOR_COLUMNS = (*PORT_PRESSURE_COLUMNS, "pressure_upstream_pa")
#: trace columns of the amplifier-reported motor speeds
SPEED_SENSOR_COLUMNS = ("speed_meas_a_rad_s", "speed_meas_b_rad_s")
#: torque commands, checked for saturation
TORQUE_COMMAND_COLUMNS = ("torque_cmd_a_nm", "torque_cmd_b_nm")
#: a sensor's noise as an envelope: this many standard deviations (a window of pure noise
#: has an envelope -- half its 1st-99th percentile range -- of about 2.33 sigma)
NOISE_ENVELOPE_SIGMAS = 3.0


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
    noise_envelope : Mapping[str, float]
        Sensor column -> the envelope of that sensor's noise [SI].
    rig : RigParameters or None
        The twin's rig (None for other rigs).
    provided : frozenset of str or None
        Trace columns the rig provides (None: every column of the contract).
    """

    name: str
    torque_limit: float | None
    full_scale: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    noise_envelope: Mapping[str, float] = field(default_factory=dict)
    rig: Any = None
    provided: frozenset | None = None

    def __getitem__(self, dotted_key: str) -> float:
        """A value of the twin's rig file (``"amplifier.torque_limit"``)."""
        if self.rig is None:
            raise KeyError(f"{dotted_key}: this rig has no rig file to read values from")
        return self.rig[dotted_key]


def pressure_noise_std(sensors: Mapping[str, float]) -> float:
    """Standard deviation of a pressure read-out's noise [Pa] (thesis p. 24, Figs. 16-17).

    Broadband and low-frequency noise as given, plus the 24 and 75 Hz lines (a sinusoid of
    amplitude ``a`` has a standard deviation ``a/sqrt(2)``) -- the model of
    :func:`hilqual.rig.sensors.pressure_noise`.
    """
    fs = sensors["pressure_full_scale"]
    share = math.sqrt(sensors["pressure_noise"] ** 2 + sensors["drift_noise"] ** 2
                      + 0.5 * (sensors["line_24hz"] ** 2 + sensors["line_75hz"] ** 2))
    return share * fs


def twin_view(rig) -> RigView:
    """The :class:`RigView` of a twin rig file (:class:`hilqual.rig.RigParameters`).

    Pressure sensors: full scale ``sensors.pressure_full_scale`` with the A/D quantum as
    tolerance; noise envelope :data:`NOISE_ENVELOPE_SIGMAS` standard deviations of the sensor
    noise model.  Speeds: the amplifier's speed word, whose noise is its resolution (a reading
    toggling between neighbouring words has an envelope of half a quantum).
    """
    sensors = rig.section("sensors")
    full = (sensors["pressure_full_scale"], sensors["adc_resolution"])
    pressure_noise = NOISE_ENVELOPE_SIGMAS * pressure_noise_std(sensors)
    speed_noise = rig["amplifier.speed_resolution"]
    noise = {c: pressure_noise for c in PRESSURE_SENSOR_COLUMNS}
    noise.update({c: speed_noise for c in SPEED_SENSOR_COLUMNS})
    return RigView(name=rig.name, torque_limit=rig["amplifier.torque_limit"],
                   full_scale={c: full for c in PRESSURE_SENSOR_COLUMNS},
                   noise_envelope=noise, rig=rig)
