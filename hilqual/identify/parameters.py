"""The parameters an identification moves: declared ranges → the unit cube of the optimiser.

A spec names ``rig.<section>.<key>`` or ``environment.<file>.<key>``; :func:`resolve_parameters`
finds its ``uncertain`` declaration in the rig file or the environment file
(:mod:`hilqual.uncertain`), applies the spec's narrower bounds if any, and returns a
:class:`Parameter`.  The optimiser works on ``z`` in [0, 1] per parameter, evenly in the
value (``linear``) or in its logarithm (``log``): ``z = 0`` is the lower bound, ``z = 1`` the
upper one, so one step size suits a bulk modulus [Pa] and a leakage [m³/(s·Pa)] alike.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from hilqual.errors import InputError
from hilqual.uncertain import Uncertain
from hilqual.units import parse_any_quantity, quantity_problem

__all__ = ["Parameter", "resolve_parameters", "environment_files", "split_overrides",
           "environment_overrides"]


@dataclass(frozen=True)
class Parameter:
    """One moving parameter.

    Attributes
    ----------
    key : str  as the spec writes it (``rig.hose.bulk_modulus``)
    target : str  ``"rig"`` or ``"environment"``
    name : str  the key inside its file (``hose.bulk_modulus``, ``coulomb_friction``)
    file : str  the environment file's stem (``backhoe_4410``); ``""`` for the rig
    low, high : float  the range searched [SI unit of the parameter]
    scale : str  ``linear`` or ``log``
    prior : float  where the search starts [SI], inside [low, high]
    unit : str  the unit override texts are written in (the rig schema's SI unit; an
        environment value's own unit, ``""`` for a plain number)
    per_unit : float  SI value of one ``unit``
    declared : Uncertain  the file's declaration
    """

    key: str
    target: str
    name: str
    file: str
    low: float
    high: float
    scale: str
    prior: float
    unit: str
    per_unit: float
    declared: Uncertain

    def to_unit(self, value: float) -> float:
        """``z`` ∈ [0, 1] of a value [SI] (clipped to the range)."""
        if self.scale == "log":
            z = (math.log(value) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        else:
            z = (value - self.low) / (self.high - self.low)
        return min(max(z, 0.0), 1.0)

    def from_unit(self, z: float) -> float:
        """The value [SI] at ``z`` (clipped to [0, 1])."""
        z = min(max(float(z), 0.0), 1.0)
        if self.scale == "log":
            return math.exp(math.log(self.low) + z * (math.log(self.high) - math.log(self.low)))
        return self.low + z * (self.high - self.low)

    def text(self, value: float) -> str | float:
        """The override of a value [SI] as a quantity string (a float when unitless)."""
        written = value / self.per_unit
        return written if not self.unit else f"{written!r} {self.unit}"


def _problem(message: str, spec_file: str, key: str) -> InputError:
    return InputError(message, file=spec_file, key=f"parameters.{key}")


def _narrowed(declared: Uncertain, bounds, to_si, spec_file: str, key: str) -> tuple[float, float]:
    low, high = declared.low, declared.high
    for name in ("low", "high"):
        text = getattr(bounds, name)
        if text is None:
            continue
        value = to_si(text, name)
        if not declared.contains(value):
            raise _problem(f"bounds outside the declared range: {name} {text!r} is outside "
                           f"[{declared.texts['low']}, {declared.texts['high']}] "
                           f"({declared.source})", spec_file, key)
        low, high = (value, high) if name == "low" else (low, value)
    if not low < high:
        raise _problem(f"low must be below high, got [{bounds.low}, {bounds.high}]", spec_file, key)
    if declared.scale == "log" and low <= 0:
        raise _problem("a log-scale parameter needs a positive low bound", spec_file, key)
    return low, high


def _rig_parameter(key: str, bounds, rig, spec_file: str) -> Parameter:
    from hilqual.rig import RIG_SCHEMA

    name = key.removeprefix("rig.")
    section, _, item = name.partition(".")
    if section not in RIG_SCHEMA or item not in RIG_SCHEMA[section]:
        raise _problem("unknown parameter: not a value of the rig file (dotted keys of "
                       "hilqual.rig.RIG_SCHEMA, e.g. rig.hose.bulk_modulus)", spec_file, key)
    declared = rig.uncertain.get(name)
    if declared is None:
        raise _problem(f"{name} is not declared uncertain in {rig.file}: only declared "
                       "parameters may move (add uncertain = { low, high, scale, source } "
                       "next to its value)", spec_file, key)
    unit = RIG_SCHEMA[section][item].unit

    def to_si(text: Any, which: str) -> float:
        value, problem = quantity_problem(text, unit)
        if problem is not None:
            raise _problem(f"{which}: {problem}", spec_file, key)
        return value

    low, high = _narrowed(declared, bounds, to_si, spec_file, key)
    prior = min(max(declared.prior, low), high)
    return Parameter(key, "rig", name, "", low, high, declared.scale, prior, unit, 1.0, declared)


def environment_files() -> dict[str, tuple[Path, tuple[str, ...]]]:
    """Environment file stem → (path, the sections any environment reads from it)."""
    from hilqual.environments.base import REFERENCE_DIR
    from hilqual.environments.dispatch import ENVIRONMENTS

    files: dict[str, tuple[Path, tuple[str, ...]]] = {}
    for cls in ENVIRONMENTS.values():
        stem = Path(cls.defaults_file).stem
        path, sections = files.get(stem, (REFERENCE_DIR / cls.defaults_file, ()))
        files[stem] = (path, tuple(dict.fromkeys(sections + tuple(cls.sections))))
    return files


def _unit_of(text: Any) -> str:
    if not isinstance(text, str):
        return ""
    number = text.strip().split(maxsplit=1)
    return number[1].strip() if len(number) > 1 else ""


def _environment_parameter(key: str, bounds, spec_file: str) -> Parameter:
    from hilqual.environments.base import load_parameter_file, uncertain_parameters

    _, stem, item = key.split(".", 2)
    files = environment_files()
    if stem not in files:
        raise _problem(f"unknown environment file {stem!r} (known: {', '.join(sorted(files))})",
                       spec_file, key)
    path, sections = files[stem]
    values, _ = load_parameter_file(path, sections)
    if item not in values:
        raise _problem(f"unknown parameter: {path.name} has no {item!r}", spec_file, key)
    declared = uncertain_parameters(path, sections).get(item)
    if declared is None:
        raise _problem(f"{item} is not declared uncertain in {path}: only declared "
                       "parameters may move", spec_file, key)
    unit = _unit_of(values[item])
    if unit.lower().startswith("deg"):
        raise _problem("a temperature cannot be identified (offset unit)", spec_file, key)
    per_unit = parse_any_quantity(f"1 {unit}")[0] if unit else 1.0
    dimension = parse_any_quantity(values[item])[1]

    def to_si(text: Any, which: str) -> float:
        try:
            value, found = parse_any_quantity(text)
        except ValueError as exc:
            raise _problem(f"{which}: {exc}", spec_file, key) from None
        if found != dimension:
            raise _problem(f"{which} {text!r} has dimension {found}, the parameter {dimension}",
                           spec_file, key)
        return value

    low, high = _narrowed(declared, bounds, to_si, spec_file, key)
    prior = min(max(declared.prior, low), high)
    return Parameter(key, "environment", item, stem, low, high, declared.scale, prior, unit,
                     per_unit, declared)


def resolve_parameters(spec, rig) -> tuple[Parameter, ...]:
    """The spec's parameters, in the spec's order, checked against their declarations.

    Raises
    ------
    InputError
        Unknown parameter, a parameter not declared uncertain, bounds outside the declared
        range (the message names the spec file and ``parameters.<key>``).
    """
    found = []
    for key, bounds in spec.parameters.items():
        if key.startswith("rig."):
            found.append(_rig_parameter(key, bounds, rig, spec.source))
        else:
            found.append(_environment_parameter(key, bounds, spec.source))
    return tuple(found)


def split_overrides(parameters: Sequence[Parameter], values: Sequence[float]
                    ) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """Values [SI] → (rig overrides ``{"hose.bulk_modulus": "9e8 Pa"}``, environment
    overrides by file ``{"backhoe_4410": {"coulomb_friction": "350.0 N"}}``)."""
    rig: dict[str, Any] = {}
    environment: dict[str, dict[str, Any]] = {}
    for parameter, value in zip(parameters, values):
        if parameter.target == "rig":
            rig[parameter.name] = parameter.text(value)
        else:
            environment.setdefault(parameter.file, {})[parameter.name] = parameter.text(value)
    return rig, environment


def environment_overrides(experiment, by_file: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """The experiment overrides (``{"environment.coulomb_friction": ...}``) that apply to one
    experiment: its environment reads that file and the experiment does not set the value
    itself (an experiment's own value is part of what it tests, e.g. B6's inertias)."""
    if experiment.environment is None or not by_file:
        return {}
    stem, reads = _reads(experiment.environment.kind)
    own = set(experiment.environment.parameters) | {k.removeprefix("environment.")
                                                    for k in experiment.sweep}
    return {f"environment.{name}": value for name, value in by_file.get(stem, {}).items()
            if name in reads and name not in own}


@functools.lru_cache(maxsize=None)
def _reads(kind: str) -> tuple[str, frozenset]:
    """(file stem, parameter names) an environment kind reads from its defaults file."""
    from hilqual.environments.base import REFERENCE_DIR, load_parameter_file
    from hilqual.environments.dispatch import ENVIRONMENTS

    cls = ENVIRONMENTS[kind]
    values, _ = load_parameter_file(REFERENCE_DIR / cls.defaults_file, cls.sections)
    return Path(cls.defaults_file).stem, frozenset(values)
