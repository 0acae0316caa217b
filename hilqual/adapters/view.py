"""An adapter's :class:`hilqual.qualify.rigview.RigView`: what the qualification may know
of the rig behind it."""

from __future__ import annotations

from hilqual.adapters.fmu_rig import HARNESS_COLUMNS
from hilqual.qualify.rigview import RigView, twin_view

__all__ = ["rig_view"]


def rig_view(adapter) -> RigView:
    """The facts of ``adapter``'s rig the measuring layer and the health check read.

    The twin: :func:`hilqual.qualify.rigview.twin_view` of its rig file.  An FMU or recorded
    runs: the torque limit of the harness-side rig file (``adapter.parameters``), the
    pressure full scales the adapter states (:meth:`sensor_full_scale`, with that rig file's
    A/D quantum as tolerance), the speed word's full scale and the transducers' range of that
    rig file (H1's floors), and no rig file (its physics is not the
    rig file's); an FMU's ``provided`` columns are its outputs and what the harness writes (``time_s``,
    ``valve_cmd_v``, the references and the ``env_*`` signals).  The servo-valve rig says
    its own (:meth:`hilqual.adapters.servovalve.ServoValveAdapter.view`).
    """
    if adapter.kind == "twin":
        return twin_view(adapter.parameters)
    if adapter.kind == "servo_valve":  # its own transducers, no torque, no motor-rig file
        return adapter.view()
    parameters = adapter.parameters
    quantum = parameters["sensors.adc_resolution"]
    full_scale = {column: (value, quantum) for column, value in adapter.sensor_full_scale().items()}
    provided = None
    if adapter.kind == "fmu":
        from hilqual.environments.dispatch import ENVIRONMENTS

        environment = {f"env_{n}" for cls in ENVIRONMENTS.values() for n in cls.signal_names}
        provided = frozenset(adapter.rig.outputs) | frozenset(HARNESS_COLUMNS) | frozenset(environment)
    return RigView(name=adapter.describe()["name"], torque_limit=parameters["amplifier.torque_limit"],
                   full_scale=full_scale, speed_full_scale=parameters["motor.nominal_speed"],
                   pressure_range=parameters["sensors.pressure_full_scale"], provided=provided)
