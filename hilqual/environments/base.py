"""The description of an emulated environment, built from a parameter file and overrides.

An :class:`Environment` gathers parameters and nothing else: the
physics lives in the ``@njit`` step functions of :mod:`.cylinder` and :mod:`.backhoe`,
which the rig engine calls every 1 ms with the plain arrays this class builds:

- ``params_array()`` -> float64[:], the layout documented by each subclass;
- ``initial_state()`` -> float64[:], a fresh copy per run;
- ``port_modes`` -> ``PortModes(a, b)``, each ``"speed"`` or ``"pressure"``: what
  ``out[0]`` (port A, rod) and ``out[1]`` (port B, cap) are references for;
- ``signal_names`` -> names of ``out[2:]`` (snake_case with unit suffix; the trace adds
  ``env_``).

Parameters are read from a TOML file of defaults (``reference_data/environments/``, every
value with unit and source) updated by a mapping of overrides from the catalogue, both as
unit strings (``{"mass": "70000 lb"}``).  Validation is done by a pydantic model per
environment (unknown keys forbidden); any problem is an :class:`~hilqual.errors.InputError`
naming the file and the key.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Annotated, Any, ClassVar, Mapping, NamedTuple

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, ValidationError, ValidationInfo

from hilqual.units import (magnitude_in, parse_any_quantity, per_normalized_to_cylinder,
                           quantity_problem)
from hilqual.errors import InputError
from hilqual.uncertain import Uncertain, parse_uncertain

__all__ = [
    "PORT_MODES",
    "PortModes",
    "Environment",
    "REFERENCE_DIR",
    "quantity",
    "load_parameter_file",
    "uncertain_parameters",
    "fitted_figures",
]

PORT_MODES = ("speed", "pressure")

REFERENCE_DIR = Path(__file__).resolve().parents[2] / "reference_data" / "environments"


class PortModes(NamedTuple):
    """Control mode of the two motor units: ``a`` = rod side, ``b`` = cap side."""

    a: str
    b: str


#: parameter kind -> the dimension of its value (hilqual.units); the thesis's model quantities
#: per normalized motor speed (friction "600 lbs/(unit speed)", p. 69, and the mass in the same
#: units) have a second form, with the unit they are read in
KIND_DIMENSIONS: dict[str, str] = {
    "mass": "[mass]", "force": "[force]", "length": "[length]", "area": "[area]",
    "angle": "radian", "inertia": "[mass] * [length] ** 2", "velocity": "[velocity]",
    "frequency": "[frequency]", "pressure": "[pressure]", "force_per_pressure": "[area]",
    "viscous_friction": "[force] * [time] / [length]", "dimensionless": "dimensionless",
}
PER_NORMALIZED: dict[str, tuple[str, str, str]] = {
    "viscous_friction": ("[force] * [time]", "N/normalized", "600 lbf/normalized"),
    "mass": ("[force] * [time] ** 2", "N*s/normalized", "30000 lbf*s/normalized"),
}


def parse_kind(value: Any, kind: str) -> tuple[float, bool]:
    """``(value, per_normalized)`` of a parameter of ``kind``: SI, or [N/normalized] (resp.
    [N·s/normalized]) when written per normalized speed.  Raises ValueError with an example."""
    if kind != "dimensionless" and not isinstance(value, str):
        raise ValueError(f"needs a unit, e.g. '1.0 {_EXAMPLE_UNITS[kind]}'; got {value!r}")
    if kind in PER_NORMALIZED:
        dimension, unit, _ = PER_NORMALIZED[kind]
        per_normalized, problem = quantity_problem(value, dimension)
        if problem is None:
            return magnitude_in(value, unit), True
    si, problem = quantity_problem(value, KIND_DIMENSIONS[kind])
    if problem is not None:
        alternative = (f" or per normalized speed, e.g. {PER_NORMALIZED[kind][2]!r}"
                       if kind in PER_NORMALIZED else "")
        raise ValueError(f"{problem}{alternative}")
    return si, False


_EXAMPLE_UNITS = {"mass": "lb", "force": "lbf", "length": "m", "area": "in^2", "angle": "rad",
                  "inertia": "kg*m^2", "velocity": "m/s", "frequency": "Hz", "pressure": "psi",
                  "force_per_pressure": "N/MPa", "viscous_friction": "N*s/m",
                  "dimensionless": ""}


def quantity(kind: str, *, minimum: float | None = None, strict: bool = True,
             integer: bool = False):
    """A pydantic float field parsed from a unit string of ``kind`` into SI.

    Parameters
    ----------
    kind : str
        A key of :data:`KIND_DIMENSIONS`.
    minimum : float, optional
        Lower bound in SI; ``strict`` makes it exclusive.
    integer : bool
        The value must be a whole number (e.g. a sample count).

    A ``viscous_friction`` or ``mass`` given per normalized speed is converted with the rod
    area (``area_cap`` / ``area_ratio``, validated before it) and the validation context's
    ``displacement_m3_rad`` and ``nominal_speed_rad_s``
    (:func:`hilqual.units.per_normalized_to_cylinder`).
    """

    def parse(value: Any, info: ValidationInfo) -> float:
        si, per_normalized = parse_kind(value, kind)
        if per_normalized:
            # both per normalized rod-motor speed: divide by the rod velocity at speed 1.0
            if not info.context or "displacement_m3_rad" not in info.context:
                raise ValueError("needs the rig's displacement and nominal speed to convert "
                                 "a value per normalized speed")
            if "area_cap" not in info.data or "area_ratio" not in info.data:
                raise ValueError("needs valid 'area_cap' and 'area_ratio' to convert "
                                 "a value per normalized speed")
            si = per_normalized_to_cylinder(
                si, area_m2=info.data["area_cap"] / info.data["area_ratio"],
                displacement_m3_rad=info.context["displacement_m3_rad"],
                nominal_speed_rad_s=info.context["nominal_speed_rad_s"])
        if integer and si != round(si):
            raise ValueError(f"must be a whole number, got {value!r}")
        if minimum is not None and (si <= minimum if strict else si < minimum):
            if minimum == 0.0:
                rule = "must be positive" if strict else "must not be negative"
            else:
                rule = f"must be {'>' if strict else '>='} {minimum:g}"
            raise ValueError(f"{rule}, got {value!r}")
        return float(si)

    return Annotated[float, BeforeValidator(parse)]


class ParameterModel(BaseModel):
    """Base of the per-environment pydantic models: frozen, unknown keys forbidden."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def load_parameter_file(path: Path, sections: tuple[str, ...]) -> tuple[dict, dict]:
    """Read ``{key: {value, source}}`` tables from the given sections of a TOML file.

    An entry may also say ``fitted_to = ["C2"]``: the figures its value was chosen with
    (:func:`fitted_figures` reads them), and ``uncertain = { low, high, scale, source }``:
    the declared range of a value not known exactly (:mod:`hilqual.uncertain`; validated
    here, read by :func:`uncertain_parameters`).

    Returns
    -------
    (dict, dict)
        Values as written (unit strings) and their sources, by key.
    """
    values, sources, _ = _read_parameter_file(path, sections)
    return values, sources


def uncertain_parameters(path: Path, sections: tuple[str, ...]) -> dict[str, Uncertain]:
    """key -> the declared range (:class:`hilqual.uncertain.Uncertain`, bounds in SI base
    units) of every parameter of the file that declares one."""
    return _read_parameter_file(path, sections)[2]


def _read_parameter_file(path: Path, sections: tuple[str, ...]) -> tuple[dict, dict, dict]:
    try:
        with open(path, "rb") as handle:
            document = tomllib.load(handle)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"cannot read the environment parameter file: {exc}", file=path)
    values, sources, uncertain = {}, {}, {}
    for section in sections:
        for key, entry in document.get(section, {}).items():
            if not isinstance(entry, dict) or "value" not in entry or "source" not in entry:
                raise InputError("each parameter needs a 'value' (with its unit) and a "
                                 "'source'", file=path, key=f"{section}.{key}")
            extra = set(entry) - {"value", "source", "fitted_to", "uncertain"}
            if extra:
                raise InputError(f"unknown field {sorted(extra)[0]!r} (allowed: value, source, "
                                 "fitted_to, uncertain)", file=path, key=f"{section}.{key}")
            values[key], sources[key] = entry["value"], entry["source"]
            if "uncertain" in entry:
                uncertain[key] = _uncertain(entry, path, f"{section}.{key}")
    return values, sources, uncertain


def _uncertain(entry: dict, path: Path, dotted: str) -> Uncertain:
    """The declared range of one entry; each bound must have the dimension of the value (in
    the same form: per normalized speed when the value is)."""
    try:
        value, dimension = parse_any_quantity(entry["value"])
    except ValueError as exc:
        raise InputError(str(exc), file=path, key=dotted) from None

    def to_si(text: Any, name: str) -> float:
        where = f"{dotted}.uncertain.{name}"
        try:
            bound, bound_dimension = parse_any_quantity(text)
        except ValueError as exc:
            raise InputError(str(exc), file=path, key=where) from None
        if bound_dimension != dimension:
            raise InputError(f"{text!r} has dimension {bound_dimension}, the value "
                             f"{entry['value']!r} has {dimension}", file=path, key=where)
        return bound

    return parse_uncertain(entry["uncertain"], value=value, to_si=to_si, file=str(path),
                           key=dotted)


def fitted_figures(path: Path, sections: tuple[str, ...], overridden=()) -> dict[str, tuple[str, ...]]:
    """figure id -> the parameters of a file whose values were chosen with it (``fitted_to``).

    A parameter in ``overridden`` (a catalogue override) no longer holds the fitted value.
    """
    try:
        with open(path, "rb") as handle:
            document = tomllib.load(handle)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"cannot read the environment parameter file: {exc}", file=path)
    out: dict[str, list[str]] = {}
    for section in sections:
        for key, entry in document.get(section, {}).items():
            if key in overridden or not isinstance(entry, dict):
                continue
            figures = entry.get("fitted_to", [])
            if not isinstance(figures, list) or not all(isinstance(f, str) for f in figures):
                raise InputError('fitted_to must list figure ids, e.g. fitted_to = ["C2"]',
                                 file=path, key=f"{section}.{key}.fitted_to")
            for figure in figures:
                out.setdefault(figure, []).append(f"environment.{key}")
    return {figure: tuple(keys) for figure, keys in out.items()}


@dataclass(frozen=True)
class Environment:
    """An emulated environment: validated SI parameters and the plain arrays for its step.

    Build one with :meth:`from_config` (or :func:`hilqual.environments.make_environment`).

    Attributes
    ----------
    values : Mapping[str, float]
        Parameters in SI, by key as written in the parameter file.
    wording : Mapping[str, Any]
        The values as written (for the report).
    sources : Mapping[str, str]
        Where each value came from (thesis page or figure, "chosen: ..." or the catalogue).
    displacement_m3_rad : float
        Motor displacement k_d of the rig [m³/rad].
    nominal_speed_rad_s : float
        Speed of normalized speed 1.0 [rad/s].
    """

    name: ClassVar[str] = "none"
    kind: ClassVar[int] = 0
    port_modes: ClassVar[PortModes] = PortModes("speed", "speed")
    signal_names: ClassVar[tuple[str, ...]] = ()
    defaults_file: ClassVar[str] = ""
    sections: ClassVar[tuple[str, ...]] = ("parameters",)
    schema: ClassVar[type[ParameterModel]] = ParameterModel

    values: Mapping[str, float]
    displacement_m3_rad: float
    nominal_speed_rad_s: float
    wording: Mapping[str, Any] = field(default_factory=dict)
    sources: Mapping[str, str] = field(default_factory=dict)

    @classmethod
    def from_config(cls, config: Mapping[str, Any] | None = None, *,
                    displacement_m3_rad: float, nominal_speed_rad_s: float,
                    file: str | Path | None = None) -> "Environment":
        """Defaults from :attr:`defaults_file`, updated by ``config``, validated.

        Parameters
        ----------
        config : mapping, optional
            Overrides ``{key: "value unit"}`` (or ``{key: {"value": ..., "source": ...}}``).
        displacement_m3_rad : float
            Rig motor displacement k_d [m³/rad].
        nominal_speed_rad_s : float
            Normalized speed 1.0 [rad/s].
        file : str or Path, optional
            Where ``config`` came from, for error messages.

        Raises
        ------
        InputError
            Unknown key, bad unit, out-of-range value; names the file and the key.
        """
        for name, value in (("displacement_m3_rad", displacement_m3_rad),
                            ("nominal_speed_rad_s", nominal_speed_rad_s)):
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise InputError(f"must be a positive number, got {value!r}", file=file, key=name)
        raw, sources, origin = cls._gather(config, file)
        context = {"displacement_m3_rad": float(displacement_m3_rad),
                   "nominal_speed_rad_s": float(nominal_speed_rad_s)}
        try:
            model = cls.schema.model_validate(raw, context=context)
        except ValidationError as exc:
            error = exc.errors()[0]
            key = str(error["loc"][0]) if error["loc"] else None
            problem = error["msg"].removeprefix("Value error, ")
            if error["type"] == "missing":
                problem = "missing parameter (no default and no override)"
            raise InputError(problem, file=origin.get(key, file), key=key) from None
        environment = cls(values=MappingProxyType(model.model_dump()),
                          displacement_m3_rad=float(displacement_m3_rad),
                          nominal_speed_rad_s=float(nominal_speed_rad_s),
                          wording=MappingProxyType(raw), sources=MappingProxyType(sources))
        problem = environment.check()
        if problem is not None:
            key, message = problem
            raise InputError(message, file=origin.get(key, file), key=key)
        return environment

    @classmethod
    def _gather(cls, config, file) -> tuple[dict, dict, dict]:
        """Defaults updated by ``config``: (values as written, sources, file of each key)."""
        defaults_path = REFERENCE_DIR / cls.defaults_file
        raw, sources = load_parameter_file(defaults_path, cls.sections)
        origin = {key: defaults_path for key in raw}
        allowed = set(cls.schema.model_fields)
        for key in raw:
            if key not in allowed:
                raise InputError(f"unknown parameter for {cls.name}", file=defaults_path, key=key)
        for key, value in dict(config or {}).items():
            if key not in allowed:
                raise InputError(f"unknown {cls.name} parameter; allowed keys: "
                                 + ", ".join(sorted(allowed)), file=file, key=key)
            if isinstance(value, Mapping):
                sources[key] = str(value.get("source", "catalogue override"))
                value = value.get("value")
            else:
                sources[key] = "catalogue override"
            raw[key], origin[key] = value, file
        return raw, sources, origin

    def check(self) -> tuple[str, str] | None:
        """Cross-parameter check: ``(key, problem)`` or None.  Subclasses extend it."""
        return None

    @property
    def out_length(self) -> int:
        """Length of the step's ``out`` array: 2 port references + the internal signals."""
        return 2 + len(self.signal_names)

    def params_array(self) -> np.ndarray:
        """Parameters as float64[:] in the layout of the step function."""
        raise NotImplementedError

    def initial_port_pressures(self) -> tuple[float, float]:
        """Hose pressures [Pa] of ports A and B that hold the initial state still (default 0)."""
        return 0.0, 0.0

    def initial_state(self) -> np.ndarray:
        """A fresh float64[:] state for the start of a run."""
        raise NotImplementedError
