"""Requirement H1 on an experiment's trace: which signals, which limits, which floors.

:func:`hilqual.metrics.health.record_health` does the checking on raw arrays; this module
picks what it checks from the trace and the rig (:class:`~hilqual.qualify.rigview.RigView`):

- decaying oscillation and NaN: the work-port pressure sensors and the amplifier-reported
  motor speeds -- what the valve under test sees of the emulation (an FMU or recorded rig
  checks the columns it provides).  The supply's orifice-meter transducer is not among
  them: the flow controller feeds its noise back, so its reading wanders with no limit
  cycle; F1 judges the supply.  Floors: on the quiet re-run (:func:`quiet_health`) 1 psi and
  0.02 rad/s; on the record, 3 % of the sensor's full scale beside a quiet re-run, 1 %
  without one (:func:`experiment_health`);
- saturation: both torque commands against the available torque;
- full scale: every pressure sensor with a known full scale;
- command changes: the experiment's own (``Experiment.change_times``: steps, stairs, the
  start and end of ramps and chirps, valve and switch changes).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hilqual.metrics.health import (
    QUIET_FLOOR_PRESSURE_PA,
    QUIET_FLOOR_SPEED_RAD_S,
    RECORD_SHARE_ALONE,
    RECORD_SHARE_WITH_QUIET,
    HealthMetrics,
    record_health,
)
from hilqual.qualify.arrays import TraceArrays
from hilqual.qualify.rigview import (
    PORT_PRESSURE_COLUMNS,
    PRESSURE_SENSOR_COLUMNS,
    SPEED_SENSOR_COLUMNS,
    TORQUE_COMMAND_COLUMNS,
    RigView,
)
from hilqual.units import pa_to_psi

if TYPE_CHECKING:  # the catalogue's schema: its types only (the catalogue reads this layer)
    from hilqual.catalogue.schema import Experiment

__all__ = ["experiment_health", "quiet_health", "OSCILLATION_COLUMNS"]

#: the signals of H1's limit-cycle check: what the valve under test sees of the emulation
OSCILLATION_COLUMNS = (*PORT_PRESSURE_COLUMNS, *SPEED_SENSOR_COLUMNS)


def _display() -> dict[str, tuple[float, str]]:
    display = {c: (pa_to_psi(1.0), "psi") for c in PRESSURE_SENSOR_COLUMNS}
    display.update({c: (1.0, "rad/s") for c in SPEED_SENSOR_COLUMNS})
    return display


def _full_scale(column: str, rig: RigView) -> float:
    """The full-scale reading of a checked column [SI]: the rig's own, else the range of its
    transducers (0 when the rig says neither)."""
    if column in SPEED_SENSOR_COLUMNS:
        return rig.speed_full_scale or 0.0
    return rig.full_scale.get(column, (rig.pressure_range or 0.0, 0.0))[0]


def experiment_health(experiment: Experiment, trace, rig: RigView, *,
                      quiet: bool = False, arrays: TraceArrays | None = None) -> HealthMetrics:
    """H1 of one run of ``experiment`` (its trace on ``rig``), read on the record.

    ``quiet``: a quiet re-run of the experiment judges its limit cycles
    (:func:`quiet_health`), so the record's own oscillation check fails only above 3 % of the
    sensor's full scale; without one the floor is 1 %.  Combine the two with
    :func:`hilqual.metrics.health.with_quiet`.  ``arrays``: the trace's columns as the run's
    metrics read them (:class:`~hilqual.qualify.arrays.TraceArrays`; default: read here).
    """
    read = TraceArrays(trace) if arrays is None or arrays.trace is not trace else arrays
    share = RECORD_SHARE_WITH_QUIET if quiet else RECORD_SHARE_ALONE
    oscillation = {c: (read[c], share * _full_scale(c, rig))
                   for c in OSCILLATION_COLUMNS if c in read}
    torque = {}
    if rig.torque_limit is not None:
        torque = {c: (read[c], rig.torque_limit) for c in TORQUE_COMMAND_COLUMNS if c in read}
    full_scale = {c: (read[c], *rig.full_scale[c]) for c in rig.full_scale if c in read}
    return record_health(read["time_s"], oscillation=oscillation, torque=torque,
                         full_scale=full_scale,
                         change_times=experiment.change_times(), display=_display())


def quiet_health(experiment: Experiment, trace) -> HealthMetrics:
    """H1's limit-cycle check on the quiet re-run of ``experiment`` (its ``trace``): floors
    of 1 psi on the pressures and 0.02 rad/s on the speeds."""
    read = TraceArrays(trace)
    floors = {c: QUIET_FLOOR_PRESSURE_PA for c in PORT_PRESSURE_COLUMNS}
    floors.update({c: QUIET_FLOOR_SPEED_RAD_S for c in SPEED_SENSOR_COLUMNS})
    oscillation = {c: (read[c], floors[c]) for c in OSCILLATION_COLUMNS if c in read}
    return record_health(read["time_s"], oscillation=oscillation, torque={},
                         full_scale={}, change_times=experiment.change_times(),
                         record="quiet", display=_display())
