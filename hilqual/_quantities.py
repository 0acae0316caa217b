"""Quantities written by people, parsed into SI floats: the parser behind
:func:`hilqual.units.quantity_problem`, :func:`~hilqual.units.parse_quantity`,
:func:`~hilqual.units.parse_any_quantity` and :func:`~hilqual.units.magnitude_in`.

A text is a number and a unit (``"300 psi"``).  Where its unit alone says the answer -- a
multiplicative unit, whose number pint turns into SI as ``number * factor``, or a unit of the
wrong dimension -- the unit is asked once per target (:func:`_unit_answer`) and every number
in it answered without pint; any other text (an offset unit converted, a missing unit, a bool)
is answered by :func:`_parse`, pint's own, remembered by text.  Every answer is pint's to the
bit; the questions go through :mod:`hilqual._units_pint`, which remembers them on disk.
"""

from __future__ import annotations

import functools
import math
import re

import numpy as np

from hilqual import _units_pint
from hilqual._units_pint import answer as _answer
from hilqual._units_pint import magnitude_as, registry
from hilqual.errors import InputError

__all__ = ["quantity_problem", "parse_quantity", "parse_any_quantity", "magnitude_in",
           "texts_answered_alone", "PROBE", "plain_factor"]

#: the values a conversion is probed with: a product by one factor gives each to the bit
#: (an offset conversion does not: 7e-9 degC is 273.150000007 K, and back is not 7e-9)
PROBE = np.array([0.0, 1.0, -2.5, 1.0e3, 7.0e-9])


def plain_factor(converted: np.ndarray) -> float | None:
    """The factor by which a conversion turned :data:`PROBE` into ``converted``, or None
    where the conversion is not that one product (an offset unit's, a logarithmic one's)."""
    factor = float(converted[1])
    return factor if np.array_equal(converted, PROBE * factor) else None


# A number, then the unit text (possibly empty).  Splitting here lets offset units such as
# "30 degC" parse (pint refuses ``30 * degC`` as an expression).
_QUANTITY_RE = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*")


#: Example entries shown in error messages, one per dimension.
_EXAMPLE_TEXTS = (
    "300 psi", "2.5 s", "0.1 normalized", "2.1 gpm", "30000 lb", "600 lbf",
    "600 lbf/normalized", "250 kg*m^2", "0.2 m", "0.01 m^2",
)


@functools.cache
def _examples() -> dict:
    ureg = registry()
    examples = {
        ureg.Quantity(_QUANTITY_RE.fullmatch(t).group(2)).dimensionality: f'"{t}"'
        for t in _EXAMPLE_TEXTS
    }
    examples[ureg.get_dimensionality("[temperature]")] = '"30 degC"'
    examples[ureg.get_dimensionality("1/[time]")] = '"0.1 normalized" or "12 Hz"'
    return examples


def _unit(text: str):
    """``text`` as a pint unit (pint's own parser: no ``eval``; ``kg·m²`` is understood).
    Raises ValueError for unbalanced parentheses or a power beyond ±12, and whatever pint
    raises (TokenError, AssertionError, ZeroDivisionError, OverflowError ...) for an
    expression it cannot evaluate: callers turn any of them into "unknown unit"."""
    if text.count("(") != text.count(")"):
        raise ValueError("unbalanced parentheses")
    unit = registry().Unit(text)
    if any(not math.isfinite(power) or abs(power) > 12 for power in
           unit.dimensionality.values()):
        raise ValueError("a unit raised to a power beyond ±12")
    return unit


def _why(exc: BaseException) -> str:
    text = str(exc).strip()
    return f"{type(exc).__name__}: {text}" if text and not isinstance(exc, ValueError) else \
        (text or type(exc).__name__)


def _dimensionality(dimension_or_unit: str):
    """Dimensionality of a ``"[pressure]"``-style dimension or of a unit such as ``"Pa"``."""
    if "[" in dimension_or_unit:
        return registry().get_dimensionality(dimension_or_unit)
    return registry().Unit(dimension_or_unit).dimensionality


def _example(dimensionality) -> str:
    return _examples().get(dimensionality, "a number followed by a unit")


_units_pint.set_warm_up(_examples)  # the first questions a new registry is asked


def quantity_problem(text: object, dimension_or_unit: str) -> tuple[float | None, str | None]:
    """Parse ``text`` and return ``(value, None)`` or ``(None, problem)``; never raises.

    The value is in SI base units when ``dimension_or_unit`` is a dimension
    (``"[pressure]"`` → Pa), otherwise in that unit (``"degC"`` → °C, ``"rad/s"``).
    A bare number is accepted only for a dimensionless target.  The answer for a text and
    target seen before is remembered (a sweep parses the same rig values for every sample).
    """
    if isinstance(text, (str, int, float)) and isinstance(dimension_or_unit, str):
        if type(text) in (str, int, float):  # not a bool: _parse refuses it
            answer = _product(str(text), dimension_or_unit)
            if answer is not None:
                return answer
        return _quantity_problem(type(text), text, dimension_or_unit)
    return _parse(text, dimension_or_unit)


def _product(text: str, dimension_or_unit: str) -> tuple[float | None, str | None] | None:
    """:func:`_parse`'s answer to ``text`` from what its unit alone says (:func:`_unit_answer`),
    or None where that is not enough (an offset or unknown unit, a missing one, a value that
    is not finite: :func:`_parse` then answers the text itself).

    pint gives a number written in a multiplicative unit as ``number * factor``, so the
    product is its answer to the bit, and a unit of the wrong dimension is wrong whatever the
    number; the unit is asked once per target, so a new number in a known unit (a sweep's
    sampled values) needs neither pint nor the memo."""
    match = _QUANTITY_RE.fullmatch(text)
    if match is None:
        return None
    factor, mismatch = _unit_answer(match.group(2), dimension_or_unit)
    if factor is not None:
        value = float(match.group(1)) * factor
        return (value, None) if math.isfinite(value) else None
    return None if mismatch is None else (None, f"{text!r}{mismatch}")


@functools.lru_cache(maxsize=1024)
def _unit_answer(unit_text: str, dimension_or_unit: str) -> tuple:
    return _answer("unit", _key(str, unit_text, dimension_or_unit),
                   (unit_text, dimension_or_unit))


def _probed_unit(unit_text: str, dimension_or_unit: str) -> tuple:
    """``(factor, None)``: the factor by which pint turns a number in ``unit_text`` into SI (a
    dimension) or into the unit ``dimension_or_unit`` -- what :func:`_parse` computes, asked of
    the probe values; ``(None, why)`` for a unit of another dimension (``why`` follows the
    text in :func:`_parse`'s problem); ``(None, None)`` where the conversion is not a plain
    product, the unit is unknown or missing."""
    try:
        expected = _dimensionality(dimension_or_unit)
        if not unit_text and expected:
            return None, None
        quantity = registry().Quantity(PROBE, _unit(unit_text or "dimensionless"))
        if quantity.dimensionality != expected:
            return None, _mismatch(quantity.dimensionality, expected, unit_text)
        converted = (quantity.to_base_units().magnitude if "[" in dimension_or_unit
                     else quantity.m_as(dimension_or_unit))
    except Exception:  # noqa: BLE001 - pint's parser raises many kinds on bad text
        return None, None
    return plain_factor(converted), None


def _mismatch(dimensionality, expected, unit_text: str) -> str:
    """What follows a text of the dimension ``dimensionality`` in its problem."""
    hint = ""
    if re.search(r"\blbs?\b", unit_text):
        hint = " ('lb' is pound-mass; write 'lbf' for a force in pounds)"
    return (f" has dimension {dimensionality}, expected {expected}{hint}; "
            f"write e.g. {_example(expected)}")


def magnitude_in(text: str, unit: str) -> float:
    """``Quantity(text).m_as(unit)`` (:func:`hilqual._units_pint.magnitude_as`) of a quantity
    text already checked to have the dimension of ``unit``: a number in a unit of a plain
    factor is that number times the factor (:func:`_product`), any other text pint's."""
    answer = _product(text, unit)
    if answer is not None and answer[1] is None:
        return answer[0]
    return magnitude_as(text, unit)


def _key(kind: type, text, target: str) -> str:
    return f"{kind.__module__}.{kind.__qualname__}|{text!r}|{target}"


#: how many texts were answered one by one (not as a number times a known factor)
_ALONE = {"texts": 0}


def texts_answered_alone() -> int:
    """How many texts this process had answered by pint (or its memo) one by one: the texts
    :func:`_product` cannot answer, whose number each needs pint's registry when it is new."""
    return _ALONE["texts"]


@functools.lru_cache(maxsize=4096)
def _quantity_problem(kind: type, text, dimension_or_unit: str):
    """:func:`_parse` by (the text's type, the text, the target): ``1`` and ``1.0`` and
    ``True`` are equal keys to a dict, not the same input."""
    _ALONE["texts"] += 1
    return _answer("quantity", _key(kind, text, dimension_or_unit), (text, dimension_or_unit))


def _parse(text: object, dimension_or_unit: str) -> tuple[float | None, str | None]:
    expected = _dimensionality(dimension_or_unit)
    example = _example(expected)
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        return None, f"expected a quantity string such as {example}, got {text!r}"
    if not isinstance(text, str):
        text = str(text)
    match = _QUANTITY_RE.fullmatch(text)
    if match is None:
        return None, f"cannot parse {text!r} as a quantity; write e.g. {example}"
    magnitude, unit_text = float(match.group(1)), match.group(2)
    if not unit_text and expected:
        return None, f"missing unit in {text!r}; write e.g. {example}"
    try:
        quantity = registry().Quantity(magnitude, _unit(unit_text or "dimensionless"))
    except Exception as exc:  # noqa: BLE001 - pint's parser raises many kinds on bad text
        return None, f"unknown unit in {text!r} ({_why(exc)}); write e.g. {example}"
    if quantity.dimensionality != expected:
        return None, f"{text!r}{_mismatch(quantity.dimensionality, expected, unit_text)}"
    unit = None if "[" in dimension_or_unit else dimension_or_unit
    value = quantity.to_base_units().magnitude if unit is None else quantity.m_as(unit)
    if not math.isfinite(value):
        return None, f"{text!r} is not a finite value"
    return float(value), None


def parse_quantity(text: object, dimension_or_unit: str, *, file=None, key=None) -> float:
    """Parse a quantity written by a person into a float.

    Parameters
    ----------
    text : str
        Number and unit, e.g. ``"300 psi"``, ``"0.1 normalized"``, ``"30 degC"``.
    dimension_or_unit : str
        Either a pint dimension (``"[pressure]"``; the result is in SI base units, Pa) or a
        unit (``"rad/s"``, ``"degC"``; the result is in that unit and must have its dimension).
    file, key : str, optional
        Where the text came from, for the error message.

    Returns
    -------
    float
        The value in SI base units or in the requested unit.

    Raises
    ------
    InputError
        Missing unit, unknown unit, wrong dimension or unparseable text; the message names
        ``file`` and ``key`` and shows an example of a valid entry.
    """
    value, problem = quantity_problem(text, dimension_or_unit)
    if problem is not None:
        raise InputError(problem, file=file, key=key)
    return value


def _canonical(dimensionality) -> str:
    """A dimensionality as a string independent of how the unit was written."""
    if not dimensionality:
        return "dimensionless"
    return " * ".join(f"{name} ** {power:g}" for name, power in sorted(dimensionality.items()))


def parse_any_quantity(text: object) -> tuple[float, str]:
    """Parse a quantity of any dimension: ``(value in SI base units, dimensionality)``.

    For sweep values and reported values whose dimension is not known in advance; a bare
    number is dimensionless.  The dimensionality string is canonical (sorted), so two
    values have the same dimension exactly when the strings are equal.  Raises ValueError for unparseable text or an unknown unit.
    """
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        return float(text), "dimensionless"
    match = _QUANTITY_RE.fullmatch(text) if isinstance(text, str) else None
    if match is None:
        raise ValueError(f"cannot parse {text!r} as a quantity, e.g. \"250 kg*m^2\"")
    dimensionality, why = _dimensions(match.group(2) or "dimensionless")
    if why is not None:
        raise ValueError(f"unknown unit in {text!r} ({why})")
    value, problem = quantity_problem(text, dimensionality)
    if problem:
        raise ValueError(problem)
    return value, dimensionality


@functools.lru_cache(maxsize=1024)
def _dimensions(unit_text: str) -> tuple:
    """:func:`_dims` of a unit text, asked once per process."""
    return _answer("dims", _key(str, unit_text, ""), (unit_text,))


def _dims(unit_text: str) -> tuple:
    """``(canonical dimensionality, None)`` of a unit text, or ``(None, why it is unknown)``."""
    try:
        return _canonical(_unit(unit_text).dimensionality), None
    except Exception as exc:  # noqa: BLE001 - pint's parser raises many kinds on bad text
        return None, _why(exc)


_units_pint.LEAVES.update(quantity=lambda text, target: _parse(text, target), dims=_dims,
                          unit=_probed_unit)
_units_pint.PER_VALUE.add("quantity")
