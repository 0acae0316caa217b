"""The servo-valve rig as a rig adapter (kind ``"servo_valve"``; :mod:`hilqual.servovalve`).

A kind of its own rather than the twin with another model: its rig file has other sections
(the twin's calibration, ``--set`` keys, approved verdicts and provenance all read the
motor-rig schema), its trace has other columns (port flows for motor speeds, no torques),
and what the qualification may know of it differs (no torque limit, no rig file for
``rig_parameter`` metrics).  ``make_adapter`` picks it for a rig file whose ``[meta]`` says
``type = "servo_valve"`` (``--rig servo-valve-ramden``).

Columns: those of :data:`hilqual.servovalve.TRACE_COLUMNS` and the environment's ``env_*``.
Motor speeds and torques are absent, so metrics on them are NaN "not provided by this rig";
in their place the trace holds each port's flow reference, metered flow, servo-pair flow and
flow demand (docs/CONTRACTS.md, "Servo-valve rig").
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from hilqual.adapters.base import file_sha256

__all__ = ["ServoValveAdapter", "SERVO_PRESSURE_SENSORS"]

#: trace columns read through the bench's pressure transducers (clipped at full scale)
SERVO_PRESSURE_SENSORS = ("pressure_a_pa", "pressure_b_pa")


class ServoValveAdapter:
    """The servo-valve load simulator (thesis ch. II, Fig. 5) on the motor rig's bench.

    Parameters
    ----------
    rig : hilqual.servovalve.ServoRig
        The rig (with any ``--set`` overrides already applied).
    """

    kind = "servo_valve"
    runs_quiet = True

    def __init__(self, rig):
        self.rig = rig

    @property
    def parameters(self):
        """The harness side's values (:meth:`hilqual.servovalve.ServoRig.harness_parameters`:
        controller step, the bench's displacement and nominal speed for the environments)."""
        return self.rig.harness_parameters()

    def describe(self) -> dict:
        """Name, description, rig file, and a SHA-256 of the rig file and its bench file."""
        path, bench = Path(self.rig.file), Path(self.rig.bench.file)
        digest = ""
        if path.is_file() and bench.is_file():
            import hashlib

            digest = hashlib.sha256((file_sha256(path) + file_sha256(bench)).encode()).hexdigest()
        return {"kind": self.kind, "name": self.rig.name,
                "description": self.rig.meta.get("description", ""), "file": str(path),
                "sha256": digest, "bench": str(bench), "parameters_sha256": self.rig.sha256}

    def sensor_full_scale(self) -> dict[str, float]:
        """Full scale [Pa] of the port transducers (the bench's ``sensors.pressure_full_scale``)."""
        full = float(self.rig["sensors.pressure_full_scale"])
        return {column: full for column in SERVO_PRESSURE_SENSORS}

    def view(self):
        """The :class:`hilqual.qualify.rigview.RigView` of this rig: the bench transducers'
        full scale, no torque limit, no motor-rig file, the columns it
        writes."""
        from hilqual.environments.dispatch import ENVIRONMENTS
        from hilqual.qualify.rigview import RigView, twin_view
        from hilqual.servovalve import TRACE_COLUMNS

        bench = twin_view(self.rig.bench)
        environment = {f"env_{n}" for cls in ENVIRONMENTS.values() for n in cls.signal_names}
        return RigView(
            name=self.rig.name, torque_limit=None,
            full_scale={c: bench.full_scale[c] for c in SERVO_PRESSURE_SENSORS},
            pressure_range=bench.pressure_range,
            provided=frozenset(TRACE_COLUMNS) | frozenset(environment))

    def quiet(self) -> "ServoValveAdapter":
        """The same rig run quiet: the bench's sensor noise and quantisation off
        (:data:`hilqual.rig.twin.QUIET_VALUES`) and the flow meters' noise off."""
        from hilqual.rig.twin import QUIET_VALUES

        return ServoValveAdapter(self.rig.with_overrides({**QUIET_VALUES,
                                                          "flow_meter.noise": "0 bar"}))

    def run(self, experiment_id: str, scenario, seed: int) -> pd.DataFrame:
        """Simulate ``scenario``; see :func:`hilqual.servovalve.simulate` (raises
        :class:`hilqual.servovalve.NotEmulated` for a run the rig cannot emulate)."""
        from hilqual import citations
        from hilqual.servovalve import simulate

        for key in ("Driscoll2005", "Ramden1998", "Thayer1965", "Merritt1967"):
            citations.register(key)
        trace = simulate(self.rig, scenario, seed=seed)
        trace.attrs["experiment"] = experiment_id
        return trace
