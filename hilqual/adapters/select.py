"""``--rig`` values to adapters: a twin rig file or name, an FMU, an FMU-rig file, recorded runs."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from hilqual.adapters.base import RigAdapter
from hilqual.errors import InputError

__all__ = ["make_adapter", "TRACES_PREFIX"]

TRACES_PREFIX = "traces:"


def make_adapter(spec: str | Path | None, *, overrides: Mapping[str, Any] | None = None,
                 tables=None, parameters: str | Path | None = None) -> RigAdapter:
    """The adapter a ``--rig`` value names.

    Parameters
    ----------
    spec : str or Path, optional
        ``None`` or a rig file or name (``gatech-2005``): the twin; a rig file or name whose
        ``[meta] type`` is ``"servo_valve"`` (``servo-valve-ramden``): the servo-valve rig;
        ``path/model.fmu`` or a TOML file with an ``[fmu]`` table: an FMU rig;
        ``traces:DIR``: recorded runs.
    overrides : mapping, optional
        ``--set`` rig values (dotted key -> quantity string); the twin and the servo-valve
        rig only.
    tables : hilqual.rig.controllers.Tables, optional
        The twin's controller tables (default: calibrated, cached by rig hash).
    parameters : str or Path, optional
        Recorded runs only: the rig file of the harness side (default the thesis rig).

    Raises
    ------
    InputError
        A rig file, FMU or trace folder that cannot be used (the subclass names the file),
        or rig overrides for a rig that is not the twin.
    """
    from hilqual.adapters.fmu import FmuAdapter
    from hilqual.adapters.fmu_rig import is_fmu_rig_file
    from hilqual.adapters.recorded import RecordedAdapter
    from hilqual.adapters.twin import TwinAdapter
    from hilqual.rig import load_rig
    from hilqual.servovalve.params import is_servo_rig_file

    text = None if spec is None else str(spec)
    if text is not None and is_servo_rig_file(text):
        from hilqual.adapters.servovalve import ServoValveAdapter
        from hilqual.servovalve import load_servo_rig

        return ServoValveAdapter(load_servo_rig(text, dict(overrides) if overrides else None))
    if text is not None and (text.startswith(TRACES_PREFIX) or text.lower().endswith(".fmu")
                             or is_fmu_rig_file(text)):
        if overrides:
            raise InputError(f"rig overrides ({', '.join(overrides)}) change the simulated twin "
                             "only; an FMU or recorded rig is what it is", file=text, key="--set")
        if text.startswith(TRACES_PREFIX):
            folder = text[len(TRACES_PREFIX):]
            if not folder:
                raise InputError("traces: needs a folder (--rig traces:DIR)", key="--rig")
            return RecordedAdapter(folder, load_rig(parameters))
        return FmuAdapter(text)
    return TwinAdapter(load_rig(text, dict(overrides) if overrides else None), tables)
