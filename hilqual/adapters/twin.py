"""The bundled digital twin as a rig adapter (:func:`hilqual.rig.simulate`)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from hilqual.adapters.base import file_sha256
from hilqual.rig import simulate

__all__ = ["TwinAdapter", "TWIN_PRESSURE_SENSORS"]

#: Trace columns read through the rig's pressure transducers (hilqual.rig.engine
#: ``_read_pressure``: clipped at ``sensors.pressure_full_scale``, thesis p. 33).
TWIN_PRESSURE_SENSORS = ("pressure_a_pa", "pressure_b_pa", "supply_pressure_pa",
                         "pressure_upstream_pa")


class TwinAdapter:
    """The simulated 2005 rig (thesis ch. IV-V).

    Parameters
    ----------
    rig : hilqual.rig.RigParameters
        The rig (with any ``--set`` overrides already applied).
    tables : hilqual.rig.controllers.Tables, optional
        Controller lookup tables; default the rig's calibrated tables (cached by rig hash).
    """

    kind = "twin"
    runs_quiet = True

    def __init__(self, rig, tables=None):
        self._rig = rig
        self._tables = tables

    @property
    def parameters(self):
        return self._rig

    def describe(self) -> dict:
        """Name, description, rig file and its SHA-256 (of the file as written)."""
        path = Path(self._rig.file)
        return {"kind": self.kind, "name": self._rig.name,
                "description": self._rig.meta.get("description", ""),
                "file": str(path), "sha256": file_sha256(path) if path.is_file() else "",
                "parameters_sha256": self._rig.sha256}

    def sensor_full_scale(self) -> dict[str, float]:
        """Full scale [Pa] of the four pressure transducers (rig ``sensors.pressure_full_scale``)."""
        full = float(self._rig["sensors.pressure_full_scale"])
        return {column: full for column in TWIN_PRESSURE_SENSORS}

    def quiet(self) -> "TwinAdapter":
        """The same rig run quiet (:func:`hilqual.rig.twin.quiet_rig`) with this rig's own
        controller tables: the twin can tell a limit cycle from forced ripple and noise."""
        from hilqual.rig.calibration import calibrated_tables
        from hilqual.rig.twin import quiet_rig

        tables = self._tables if self._tables is not None else calibrated_tables(self._rig)
        return TwinAdapter(quiet_rig(self._rig), tables)

    def run(self, experiment_id: str, scenario, seed: int) -> pd.DataFrame:
        """Simulate ``scenario`` (seeded sensor noise); see :func:`hilqual.rig.simulate`."""
        from hilqual import citations

        for key in ("Driscoll2005", "Manring2002", "Karnopp1985"):  # the rig, its gear ripple
            citations.register(key)                                  # and its stick-slip friction
        trace = simulate(self._rig, scenario, seed=seed, tables=self._tables)
        trace.attrs["experiment"] = experiment_id
        return trace
