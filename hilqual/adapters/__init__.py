"""Rig adapters: the boundary between the runner and a rig.

The runner builds an experiment's stimulus (a :class:`hilqual.rig.Scenario`) and asks a
:class:`RigAdapter` for its 1 kHz trace; the adapter decides what produces it:

TwinAdapter        the bundled digital twin (:func:`hilqual.rig.simulate`)
FmuAdapter         an FMU, FMI 2.0 or 3.0 co-simulation through FMPy (docs/FMU.md)
RecordedAdapter    a folder of a real rig's recordings (``hilqual stimuli export`` tells
                   the lab what to replay and record)
make_adapter       a ``--rig`` value -> the adapter
rig_view           an adapter -> the RigView the measuring layer and the health check read
"""

from hilqual.adapters.base import (
    MODE_CODES,
    CommandProfile,
    RigAdapter,
    column_unit,
    command_profile,
    file_sha256,
)
from hilqual.adapters.fmu import FmuAdapter
from hilqual.adapters.fmu_rig import FmuError, is_fmu_rig_file, load_fmu_rig
from hilqual.adapters.recorded import RecordedAdapter, TraceFolderError
from hilqual.adapters.select import TRACES_PREFIX, make_adapter
from hilqual.adapters.stimuli import export_stimuli, recorded_columns
from hilqual.adapters.twin import TwinAdapter
from hilqual.adapters.view import rig_view

__all__ = [
    "RigAdapter", "TwinAdapter", "FmuAdapter", "RecordedAdapter", "make_adapter",
    "FmuError", "TraceFolderError", "TRACES_PREFIX", "MODE_CODES", "CommandProfile",
    "command_profile", "column_unit", "file_sha256", "load_fmu_rig", "is_fmu_rig_file",
    "export_stimuli", "recorded_columns", "rig_view",
]
