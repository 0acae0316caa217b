"""Uncertain parameters: the range a rig or environment value may take, and where it comes from.

A value of a rig file (``reference_data/rigs/*.toml``) or of an environment parameter file
(``reference_data/environments/*.toml``) may declare that it is not known exactly::

    bulk_modulus = { value = "0.9e9 Pa", source = "...",
                     uncertain = { low = "0.4e9 Pa", high = "1.4e9 Pa", scale = "log",
                                   source = "the range's source" } }

``low`` and ``high`` bound the value (both inclusive, in any unit of the parameter's
dimension), ``scale`` says how an optimiser should move it (``linear``, or ``log`` for a
strictly positive value known to within a factor), ``source`` where the range comes from, and
``prior`` (optional, default the value itself) the centre an identification starts from.
Only a declared parameter may be moved by ``hilqual identify``.

:func:`parse_uncertain` is the one parser: the rig loader and the environment loader hand it
a function that turns a bound into SI with their own dimension and range checks, and it
checks the rest (known fields, order, the value inside its bounds, log needs positive
bounds).  Every problem is the caller's :class:`~hilqual.errors.InputError` subclass naming
the file and the dotted key (``hose.bulk_modulus.uncertain.low``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from hilqual.errors import InputError

__all__ = ["Uncertain", "SCALES", "UNCERTAIN_EXAMPLE", "parse_uncertain"]

#: how an uncertain value is moved: evenly in the value, or evenly in its logarithm
SCALES = ("linear", "log")
UNCERTAIN_EXAMPLE = ('uncertain = { low = "0.4e9 Pa", high = "1.4e9 Pa", scale = "log", '
                     'source = "where the range comes from" }')
_FIELDS = ("low", "high", "scale", "source", "prior")
#: relative slack of "the bounds contain the value": a value and a bound written in different
#: units (in^3/rev and m^3/rad) may differ in their last bits after conversion [1]
_CONTAIN_RTOL = 1e-9


@dataclass(frozen=True)
class Uncertain:
    """The declared range of one parameter.

    Attributes
    ----------
    low, high : float
        Bounds in the SI unit of the parameter (inclusive), ``low < high``.
    scale : str
        ``"linear"`` or ``"log"`` (then ``low > 0``).
    prior : float
        Where an identification starts [SI unit of the parameter]; the value unless given.
    source : str
        Where the range comes from.
    texts : Mapping[str, str]
        ``low``, ``high`` (and ``prior`` when given) as written, for writing the entry back.
    """

    low: float
    high: float
    scale: str
    prior: float
    source: str
    texts: Mapping[str, str]

    def contains(self, value: float) -> bool:
        """``low <= value <= high`` up to the last bits of a unit conversion."""
        slack = _CONTAIN_RTOL * max(abs(self.low), abs(self.high))
        return self.low - slack <= value <= self.high + slack

    def as_written(self) -> dict[str, str]:
        """The entry as a TOML table would hold it (texts, scale, source)."""
        out = {"low": self.texts["low"], "high": self.texts["high"], "scale": self.scale}
        if "prior" in self.texts:
            out["prior"] = self.texts["prior"]
        out["source"] = self.source
        return out


def _text(raw: Any) -> str:
    return raw if isinstance(raw, str) else repr(raw)


def parse_uncertain(entry: Any, *, value: float, to_si: Callable[[Any, str], float],
                    file: str | None, key: str,
                    error: type[InputError] = InputError) -> Uncertain:
    """Validate one ``uncertain = {...}`` table of the parameter ``key`` whose value is ``value``.

    Parameters
    ----------
    entry : mapping
        The table as parsed from TOML.
    value : float
        The parameter's value [SI unit of the parameter].
    to_si : callable
        ``to_si(text, field)`` → the bound in the parameter's SI unit; raises the caller's
        error (wrong dimension, outside the parameter's own range) naming
        ``<key>.uncertain.<field>``.
    file, key : where the entry is, for messages.
    error : the InputError subclass to raise.
    """
    where = f"{key}.uncertain"
    if not isinstance(entry, Mapping):
        raise error(f"must be a table, e.g. {UNCERTAIN_EXAMPLE}", file=file, key=where)
    extra = sorted(set(entry) - set(_FIELDS))
    if extra:
        raise error(f"unknown field {extra[0]!r} (allowed: {', '.join(_FIELDS)})",
                    file=file, key=where)
    for name in ("low", "high", "scale", "source"):
        if name not in entry:
            raise error(f"missing {name!r}; write e.g. {UNCERTAIN_EXAMPLE}", file=file, key=where)
    scale = entry["scale"]
    if scale not in SCALES:
        raise error(f"scale must be one of {', '.join(SCALES)}, got {scale!r}", file=file,
                    key=f"{where}.scale")
    source = entry["source"]
    if not isinstance(source, str) or not source.strip():
        raise error("the range needs its source (a non-empty string)", file=file,
                    key=f"{where}.source")
    low, high = to_si(entry["low"], "low"), to_si(entry["high"], "high")
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise error(f"low {_text(entry['low'])!r} must be below high {_text(entry['high'])!r}",
                    file=file, key=where)
    if scale == "log" and low <= 0:
        raise error(f"a log scale needs positive bounds, low is {_text(entry['low'])!r}",
                    file=file, key=f"{where}.low")
    texts = {"low": _text(entry["low"]), "high": _text(entry["high"])}
    prior = value
    if "prior" in entry:
        prior = to_si(entry["prior"], "prior")
        texts["prior"] = _text(entry["prior"])
    declared = Uncertain(low, high, scale, prior, source, texts)
    if not declared.contains(value):
        raise error(f"the bounds [{texts['low']}, {texts['high']}] do not contain the value",
                    file=file, key=where)
    if not declared.contains(prior):
        raise error(f"the prior {texts['prior']!r} lies outside [{texts['low']}, "
                    f"{texts['high']}]", file=file, key=f"{where}.prior")
    return declared
