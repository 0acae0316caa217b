"""Requirement H1 on an experiment's trace: which signals, which limits, which changes.

:func:`hilqual.metrics.health.record_health` does the checking on raw arrays; this module
picks what it checks from the trace and the rig (:class:`~hilqual.qualify.rigview.RigView`):

- decaying oscillation and NaN: the work-port pressure sensors and the amplifier-reported
  motor speeds -- what the valve under test sees of the emulation -- each against its sensor
  noise (an FMU or recorded rig checks the columns it provides).  The supply's orifice-meter
  transducer is not among them: the flow controller feeds its noise back, so its reading
  wanders at 1.3 times the sensor noise with no limit cycle (0.05 psi without sensor noise);
  F1 judges the supply;
- saturation: both torque commands against the available torque;
- full scale: every pressure sensor with a known full scale;
- command changes: the experiment's own (``Experiment.change_times``: steps, stairs, the
  start and end of ramps and chirps, valve and switch changes).
"""

from __future__ import annotations

from hilqual.catalogue.schema import Experiment
from hilqual.metrics.health import HealthMetrics, record_health
from hilqual.units import pa_to_psi
from hilqual.qualify.rigview import (
    PORT_PRESSURE_COLUMNS,
    PRESSURE_SENSOR_COLUMNS,
    SPEED_SENSOR_COLUMNS,
    TORQUE_COMMAND_COLUMNS,
    RigView,
)

__all__ = ["experiment_health"]


def experiment_health(experiment: Experiment, trace, rig: RigView) -> HealthMetrics:
    """H1 of one run of ``experiment`` (its trace on ``rig``)."""
    columns = set(trace.columns)
    t = trace["time_s"].to_numpy()
    oscillation = {c: (trace[c].to_numpy(), rig.noise_envelope.get(c, 0.0))
                   for c in (*PORT_PRESSURE_COLUMNS, *SPEED_SENSOR_COLUMNS) if c in columns}
    torque = {}
    if rig.torque_limit is not None:
        torque = {c: (trace[c].to_numpy(), rig.torque_limit) for c in TORQUE_COMMAND_COLUMNS
                  if c in columns}
    full_scale = {c: (trace[c].to_numpy(), *rig.full_scale[c]) for c in rig.full_scale
                  if c in columns}
    display = {c: (pa_to_psi(1.0), "psi") for c in PRESSURE_SENSOR_COLUMNS}
    display.update({c: (1.0, "rad/s") for c in SPEED_SENSOR_COLUMNS})
    return record_health(t, oscillation=oscillation, torque=torque, full_scale=full_scale,
                         change_times=experiment.change_times(), display=display)
