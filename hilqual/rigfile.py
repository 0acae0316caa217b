"""Rig files of every rig type: the one reader of their parameter tables.

A rig file has one table per part of the rig and one entry per parameter, written either as
``key = { value = "19.5 N*m", source = "appendix p. 101", fitted_to = ["S1"] }`` (with, where
the rig type allows it, ``uncertain = { low, high, scale, source }``) or, for a quick what-if,
as a bare quantity string ``key = "19.5 N*m"``.  A rig type declares its parameters as a
schema -- section -> key -> :class:`ParameterSpec` (SI unit, bounds, meaning) -- and
:func:`parse_sections` reads every section of it: a missing section or parameter, an unknown
key (with a "did you mean"), a value of the wrong dimension or out of its bounds, a malformed
``fitted_to`` is a :class:`~hilqual.errors.RigFileError` naming the file and the dotted key.
The motor-pair rig (:mod:`hilqual.rig.params`) and the servo-valve rig
(:mod:`hilqual.servovalve.params`) both read their files through it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from hilqual._toml import section_table
from hilqual.errors import RigFileError
from hilqual.errors import did_you_mean as _did_you_mean
from hilqual.units import quantity_problem

__all__ = ["ParameterSpec", "SectionValues", "parse_sections", "parse_value", "parse_entry",
           "did_you_mean", "POSITIVE", "NON_NEGATIVE", "FRACTION", "ENTRY_FIELDS"]

#: bounds ``(low, high)``: a string low is inclusive, ``None`` unbounded (scipy ``find_peaks``)
POSITIVE, NON_NEGATIVE, FRACTION = (0.0, None), ("0", None), ("0", 1.0)
#: the fields an entry may have
ENTRY_FIELDS = ("value", "source", "fitted_to", "uncertain")
_FIGURE_ID = re.compile(r"^[A-Z][0-9]{1,2}\Z")


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter of a rig type: the SI ``unit`` its value is stored in, its ``bounds``
    and what it means."""

    unit: str
    bounds: tuple = POSITIVE
    meaning: str = ""


@dataclass
class SectionValues:
    """What :func:`parse_sections` read: section -> key -> SI value, and by dotted key the
    source and the text as written, the figures a value was fitted to, its uncertainty."""

    values: dict[str, dict[str, float]] = field(default_factory=dict)
    sources: dict[str, str] = field(default_factory=dict)
    texts: dict[str, str] = field(default_factory=dict)
    fitted: dict[str, tuple[str, ...]] = field(default_factory=dict)
    uncertain: dict[str, Any] = field(default_factory=dict)


def did_you_mean(word: str, choices, *, prefix: str = "; ") -> str:
    """``"; did you mean 'x'?"`` for the closest of ``choices`` to ``word`` ("" for none)."""
    hint = _did_you_mean(word, choices)
    return prefix + hint if hint else ""


def parse_value(text: Any, spec: ParameterSpec, file: str, dotted: str) -> float:
    """A value as written -> SI float in ``spec.unit``, checked against ``spec.bounds``."""
    value, problem = quantity_problem(text, spec.unit)
    if problem is not None:
        raise RigFileError(problem, file=file, key=dotted)
    low, high = spec.bounds
    if isinstance(low, str):  # inclusive lower bound
        if value < float(low):
            raise RigFileError(f"{text!r} must be >= {low} {spec.unit}", file=file, key=dotted)
    elif low is not None and not value > low:
        raise RigFileError(f"{text!r} must be > {low} {spec.unit}", file=file, key=dotted)
    if high is not None and value > high:
        raise RigFileError(f"{text!r} must be <= {high} {spec.unit}", file=file, key=dotted)
    return value


def parse_entry(entry: Any, file: str, dotted: str, *, fields=ENTRY_FIELDS,
                example: str = '{ value = "19.5 N*m", source = "..." }'
                ) -> tuple[Any, str, tuple[str, ...]]:
    """(value as written, source, figures it was fitted to) of one parameter entry."""
    if not isinstance(entry, Mapping):
        return entry, "", ()
    extra = set(entry) - set(fields)
    if extra:
        raise RigFileError(f"unknown field {sorted(extra)[0]!r} (allowed: {', '.join(fields)})",
                           file=file, key=dotted)
    if "value" not in entry:
        raise RigFileError(f'missing "value"; write e.g. {example}', file=file, key=dotted)
    figures = entry.get("fitted_to", [])
    if not isinstance(figures, list) or not all(isinstance(f, str) and _FIGURE_ID.match(f)
                                                for f in figures):
        raise RigFileError('fitted_to must list figure ids, e.g. fitted_to = ["S1", "S3"]',
                           file=file, key=f"{dotted}.fitted_to")
    return entry["value"], str(entry.get("source", "")), tuple(figures)


def parse_sections(raw: Mapping[str, Any], schema: Mapping[str, Mapping[str, ParameterSpec]],
                   file: str, *, unknown: Callable[[str], str], fields=ENTRY_FIELDS,
                   example: str = '{ value = "19.5 N*m", source = "..." }',
                   uncertain: Callable[[Any, float, ParameterSpec, str], Any] | None = None
                   ) -> SectionValues:
    """Every section of ``schema`` read from a parsed rig file ``raw``.

    ``unknown(dotted)`` words the error of a key the schema does not have; ``uncertain(entry,
    value, spec, dotted)`` reads an entry's declared range (None: the rig type has none).
    """
    out = SectionValues()
    for section, specs in schema.items():
        table = section_table(raw, section, specs, file, error=RigFileError, unknown=unknown)
        out.values[section] = {}
        for key, spec in specs.items():
            dotted = f"{section}.{key}"
            if key not in table:
                raise RigFileError(f"missing parameter ({spec.meaning}; unit {spec.unit})",
                                   file=file, key=dotted)
            text, source, figures = parse_entry(table[key], file, dotted, fields=fields,
                                                example=example)
            value = parse_value(text, spec, file, dotted)
            out.values[section][key] = value
            out.sources[dotted], out.texts[dotted] = source, str(text)
            if figures:
                out.fitted[dotted] = figures
            declared = None if uncertain is None else uncertain(table[key], value, spec, dotted)
            if declared is not None:
                out.uncertain[dotted] = declared
    return out
