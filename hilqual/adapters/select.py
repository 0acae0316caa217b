"""``--rig`` values to adapters: one table of rig types, each saying which values it claims.

A rig type is a :class:`RigType`: its name, a test of a ``--rig`` value, the function that makes
its adapter, and the ``--set`` keys its rig files add to the twin's schema.  :data:`RIG_TYPES`
holds them in the order they are asked; the twin, which claims every other value (a rig file or
a name in reference_data/rigs, or none), is asked last.  A new rig type is one
:func:`register_rig_type` call (tests/adapters/test_new_rig_type.py adds one).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

from hilqual.adapters.base import RigAdapter
from hilqual.errors import InputError

__all__ = ["make_adapter", "rig_type_of", "register_rig_type", "RigType", "RIG_TYPES",
           "TRACES_PREFIX"]

TRACES_PREFIX = "traces:"


@dataclass(frozen=True)
class RigType:
    """One kind of rig a ``--rig`` value can name.

    Attributes
    ----------
    name : str
        For people (``--rig`` errors, docs).
    claims : callable
        ``claims(text)`` -> whether the ``--rig`` value ``text`` names a rig of this type.
    make : callable
        ``make(text, overrides=, tables=, parameters=)`` -> the :class:`RigAdapter`
        (see :func:`make_adapter` for the keywords).
    set_keys : callable, optional
        ``set_keys()`` -> {section: keys} a ``--set`` may name on such a rig file besides
        :data:`hilqual.rig.RIG_SCHEMA` (the harness side every rig shares).
    """

    name: str
    claims: Callable[[str], bool]
    make: Callable[..., RigAdapter]
    set_keys: Callable[[], Mapping[str, tuple[str, ...]]] | None = None


def _no_overrides(text: str, overrides) -> None:
    if overrides:
        raise InputError(f"rig overrides ({', '.join(overrides)}) change a simulated rig "
                         "only; an FMU or recorded rig is what it is", file=text, key="--set")


def _is_servo(text: str) -> bool:
    from hilqual.servovalve.params import is_servo_rig_file

    return is_servo_rig_file(text)


def _make_servo(text, *, overrides=None, tables=None, parameters=None):
    from hilqual.adapters.servovalve import ServoValveAdapter
    from hilqual.servovalve import load_servo_rig

    return ServoValveAdapter(load_servo_rig(text, dict(overrides) if overrides else None))


def _servo_keys():
    from hilqual.servovalve.params import SERVO_SCHEMA

    return {section: tuple(names) for section, names in SERVO_SCHEMA.items()}


def _make_recorded(text, *, overrides=None, tables=None, parameters=None):
    from hilqual.adapters.recorded import RecordedAdapter
    from hilqual.rig import load_rig

    _no_overrides(text, overrides)
    folder = text[len(TRACES_PREFIX):]
    if not folder:
        raise InputError("traces: needs a folder (--rig traces:DIR)", key="--rig")
    return RecordedAdapter(folder, load_rig(parameters))


def _is_fmu(text: str) -> bool:
    from hilqual.adapters.fmu_rig import is_fmu_rig_file

    return text.lower().endswith(".fmu") or is_fmu_rig_file(text)


def _make_fmu(text, *, overrides=None, tables=None, parameters=None):
    from hilqual.adapters.fmu import FmuAdapter

    _no_overrides(text, overrides)
    return FmuAdapter(text)


def _make_twin(text, *, overrides=None, tables=None, parameters=None):
    from hilqual.adapters.twin import TwinAdapter
    from hilqual.rig import load_rig

    return TwinAdapter(load_rig(text, dict(overrides) if overrides else None), tables)


#: the twin: every value no other type claims (asked last)
TWIN = RigType("twin", lambda text: True, _make_twin)
#: the rig types in the order they are asked
RIG_TYPES: list[RigType] = [
    RigType("servo-valve", _is_servo, _make_servo, _servo_keys),
    RigType("recorded", lambda text: text.startswith(TRACES_PREFIX), _make_recorded),
    RigType("fmu", _is_fmu, _make_fmu),
    TWIN,
]


def register_rig_type(rig_type: RigType) -> None:
    """Add a rig type, asked before the twin (a type of the same name is replaced)."""
    RIG_TYPES[:] = [t for t in RIG_TYPES if t.name != rig_type.name and t is not TWIN]
    RIG_TYPES.extend([rig_type, TWIN])


def rig_type_of(spec: str | Path | None) -> RigType:
    """The first of :data:`RIG_TYPES` that claims the ``--rig`` value ``spec`` (None: the
    twin's default rig)."""
    if spec is None:
        return TWIN
    text = str(spec)
    return next(t for t in RIG_TYPES if t.claims(text))


def make_adapter(spec: str | Path | None, *, overrides: Mapping[str, Any] | None = None,
                 tables=None, parameters: str | Path | None = None) -> RigAdapter:
    """The adapter a ``--rig`` value names.

    Parameters
    ----------
    spec : str or Path, optional
        ``None`` or a rig file or name (``gatech-2005``): the twin; a rig file or name whose
        ``[meta] type`` is ``"servo_valve"`` (``servo-valve-ramden``): the servo-valve rig;
        ``path/model.fmu`` or a TOML file with an ``[fmu]`` table: an FMU rig;
        ``traces:DIR``: recorded runs; any value a registered :class:`RigType` claims.
    overrides : mapping, optional
        ``--set`` rig values (dotted key -> quantity string); the simulated rigs only.
    tables : hilqual.rig.controllers.Tables, optional
        The twin's controller tables (default: calibrated, cached by rig hash).
    parameters : str or Path, optional
        Recorded runs only: the rig file of the harness side (default the thesis rig).

    Raises
    ------
    InputError
        A rig file, FMU or trace folder that cannot be used (the subclass names the file),
        or rig overrides for a rig that is not simulated.
    """
    rig_type = rig_type_of(spec)
    return rig_type.make(None if spec is None else str(spec), overrides=overrides,
                         tables=tables, parameters=parameters)
