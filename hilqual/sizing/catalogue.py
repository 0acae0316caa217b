"""The actuator catalogue: servo motors and gear motors with their datasheet values.

``reference_data/actuators/servo_motors.toml`` (``[[servo_motor]]``) and
``reference_data/actuators/gear_motors.toml`` (``[[gear_motor]]``); the header of each file
lists its keys.  Every value is ``{ value = "19.5 N*m", source = "..." }``, parsed once into
SI with :func:`hilqual.units.quantity_problem` (as rig files are, :mod:`hilqual.rig.params`)
and validated by pydantic with unknown keys forbidden.  Any problem is an
:class:`~hilqual.errors.InputError` naming the file, the dotted key
(``gear_motor[0].displacement``) and the problem; nothing is half-loaded.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Mapping, NamedTuple, Optional

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

from hilqual._toml import read_toml
from hilqual.errors import InputError
from hilqual.qualify.figures import REFERENCE_DATA
from hilqual.units import quantity_problem

__all__ = [
    "ACTUATORS_DIR",
    "SERVO_MOTORS_FILE",
    "GEAR_MOTORS_FILE",
    "Sourced",
    "ServoMotor",
    "GearMotor",
    "load_servo_motors",
    "load_gear_motors",
]

#: Where the bundled actuator files live.
ACTUATORS_DIR = REFERENCE_DATA / "actuators"
SERVO_MOTORS_FILE = ACTUATORS_DIR / "servo_motors.toml"
GEAR_MOTORS_FILE = ACTUATORS_DIR / "gear_motors.toml"

_EXAMPLE = '{ value = "19.5 N*m", source = "datasheet, page, table" }'


class Sourced(NamedTuple):
    """A datasheet value: SI float, the text as written, and its source."""

    si: float
    text: str
    source: str


def _sourced(unit: str, *, per_revolution: bool = False):
    """A pydantic field: ``{value, source}`` → :class:`Sourced` in ``unit``, value > 0."""

    def parse(entry: Any) -> Sourced:
        if isinstance(entry, Sourced):
            return entry
        if not isinstance(entry, Mapping):
            raise ValueError(f"write the value with its source, e.g. {_EXAMPLE}")
        extra = sorted(set(entry) - {"value", "source"})
        if extra:
            raise ValueError(f"unknown field {extra[0]!r} (allowed: value, source)")
        if "value" not in entry or not str(entry.get("source", "")).strip():
            raise ValueError(f"needs a 'value' with its unit and a non-empty 'source', e.g. {_EXAMPLE}")
        text = entry["value"]
        if per_revolution and isinstance(text, str) and not any(
                word in text for word in ("rev", "rad")):
            raise ValueError(f"{text!r}: write a displacement per revolution, e.g. "
                             '"0.58 in^3/rev" (a bare volume would be read per radian)')
        value, problem = quantity_problem(text, unit)
        if problem is not None:
            raise ValueError(problem)
        if not value > 0.0:
            raise ValueError(f"{text!r} must be positive")
        return Sourced(value, str(text), str(entry["source"]))

    return Annotated[Sourced, BeforeValidator(parse)]


Torque = _sourced("N*m")
Speed = _sourced("rad/s")
Inertia = _sourced("kg*m^2")
Pressure = _sourced("Pa")
Displacement = _sourced("m^3/rad", per_revolution=True)


class _Entry(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str = Field(min_length=1)
    name: str = Field(min_length=1)
    source: str = Field(min_length=1)


class ServoMotor(_Entry):
    """An electric servo motor: SI values (``.si``) with their wording and source."""

    rated_torque: Torque
    rated_speed: Speed
    rotor_inertia: Inertia
    max_torque: Optional[Torque] = None


class GearMotor(_Entry):
    """A hydraulic displacement unit; ``inertia`` None: scaled from the reference unit."""

    displacement: Displacement
    inertia: Optional[Inertia] = None
    max_pressure: Optional[Pressure] = None
    max_speed: Optional[Speed] = None


class _ServoMotorFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    servo_motor: list[ServoMotor] = Field(min_length=1)


class _GearMotorFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    gear_motor: list[GearMotor] = Field(min_length=1)


def _dotted(loc: tuple) -> str | None:
    key = ""
    for part in loc:
        key += f"[{part}]" if isinstance(part, int) else (f".{part}" if key else str(part))
    return key or None


def _load(path: str | Path, model: type[BaseModel], what: str) -> tuple:
    raw = read_toml(path, what=what.removesuffix(" file"))
    try:
        document = model.model_validate(raw)
    except ValidationError as exc:
        error = exc.errors()[0]
        problem = error["msg"].removeprefix("Value error, ")
        if error["type"] == "missing":
            problem = "missing key"
        elif error["type"] == "extra_forbidden":
            problem = "unknown key"
        elif error["type"] == "too_short":
            problem = f"needs at least one entry, e.g. [[{next(iter(model.model_fields))}]]"
        raise InputError(f"{what}: {problem}", file=str(path), key=_dotted(error["loc"])) from None
    table = next(iter(model.model_fields))
    entries = tuple(getattr(document, table))
    ids = [entry.id for entry in entries]
    for n, entry_id in enumerate(ids):
        if entry_id in ids[:n]:
            raise InputError(f"{what}: duplicate id {entry_id!r}", file=str(path),
                             key=f"{table}[{n}].id")
    return entries


def load_servo_motors(path: str | Path | None = None) -> tuple[ServoMotor, ...]:
    """The servo motors of ``path`` (default :data:`SERVO_MOTORS_FILE`).

    Raises
    ------
    InputError
        Missing or unreadable file, TOML error, unknown or missing key, a value without a
        unit or of the wrong dimension, a value that is not positive, a duplicate id.
    """
    return _load(SERVO_MOTORS_FILE if path is None else path, _ServoMotorFile,
                 "servo motor file")


def load_gear_motors(path: str | Path | None = None) -> tuple[GearMotor, ...]:
    """The gear motors of ``path`` (default :data:`GEAR_MOTORS_FILE`); errors as
    :func:`load_servo_motors`, and a displacement not written per revolution or radian."""
    return _load(GEAR_MOTORS_FILE if path is None else path, _GearMotorFile, "gear motor file")
