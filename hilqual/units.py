"""Units at the edges: one pint registry for hilqual, SI floats inside.

Values written by people (catalogue entries, rig files, figures) carry their unit as a
string -- ``"300 psi"``, ``"2.1 gpm"``, ``"0.1 normalized"``, ``"30 degC"`` -- and are parsed
once, here, into plain floats in SI.  Physics code never converts units.

Units defined on top of pint's defaults
---------------------------------------
``normalized`` (aliases ``normalized_speed``, ``unit_speed``)
    Normalized motor speed: 1.0 = 3000 rpm = 314.159 rad/s (thesis Fig. 25 caption:
    "A speed of 1 corresponds to approximately 7.53 GPM"; Fig. 34 text: "3000 rpms = 1").
``gpm`` (alias ``GPM``)
    US gallon per minute, 6.309e-5 m³/s.
``rev``
    Alias of pint's ``revolution`` (displacements in ``in^3/rev``).

Pounds
------
``lb`` (and ``lbs``) is pint's **pound-mass** (0.4536 kg): ``mass = "30000 lb"``.  A force in
pounds is written ``lbf``.  The thesis's viscous friction "600 lbs/(unit speed)" (Fig. 44
text) is a force per normalized speed and is written ``"600 lbf/normalized"``; in SI it is a
force per motor shaft speed [N·s/rad], which :func:`motor_friction_to_cylinder` turns into the
cylinder's linear viscous coefficient [N·s/m] for a given piston area and motor displacement.

The registry is private to hilqual (pint's application registry is not touched) and built
when a text is first parsed that :mod:`hilqual._units_pint` does not remember: the answers are
pint's, kept on disk, so a run whose texts were seen before does not import pint.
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

__all__ = [  # noqa: F822 - ureg is made by __getattr__ at its first use
    "ureg",
    "registry",
    "magnitude_as",
    "NORMALIZED_SPEED_RAD_S",
    "parse_quantity",
    "quantity_problem",
    "texts_answered_alone",
    "parse_any_quantity",
    "magnitude_in",
    "convert",
    "psi_to_pa",
    "pa_to_psi",
    "gpm_to_m3_s",
    "m3_s_to_gpm",
    "lb_to_kg",
    "kg_to_lb",
    "lbf_to_n",
    "n_to_lbf",
    "normalized_to_rad_s",
    "rad_s_to_normalized",
    "degf_to_degc",
    "degc_to_degf",
    "motor_friction_to_cylinder",
    "cylinder_friction_to_motor",
    "METRIC_UNITS",
    "metric_unit",
    "metric_si_unit",
    "PSI_PA",
    "STANDARD_GRAVITY_M_S2",
    "per_normalized_to_cylinder",
    "cylinder_to_per_normalized",
]


def __getattr__(name: str):
    if name == "ureg":  # ``units.ureg``: the registry, built when first asked for
        return registry()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: Normalized speed 1.0 in rad/s (3000 rpm, thesis Fig. 25 caption).
NORMALIZED_SPEED_RAD_S = 3000.0 * 2.0 * math.pi / 60.0
#: One psi in Pa (lbf/in², exact from the international pound and inch).
PSI_PA = 4.4482216152605 / 0.0254**2
#: Standard gravity [m/s²] (exact, CGPM 1901): the boom's weight (thesis p. 80).
STANDARD_GRAVITY_M_S2 = 9.80665

#: Metric-name suffix -> unit of the value (a metric's unit is its name's suffix).
METRIC_UNITS = {
    "db_per_decade": "dB/decade", "psi_s": "psi/s", "in3_rev": "in^3/rev", "kg_m2": "kg*m^2",
    "normalized": "normalized", "ratio": "1", "pct": "%", "psi": "psi", "gpm": "gpm",
    "rpm": "rpm", "hz": "Hz", "nm": "N*m", "s": "s", "m": "m", "v": "V", "c": "degC",
}
#: the SI unit a metric is computed in before it is shown in its own unit (None: no conversion)
_SI_OF_METRIC_UNIT = {"psi": "Pa", "psi/s": "Pa/s", "normalized": "rad/s", "gpm": "m^3/s",
                      "rpm": "rad/s", "in^3/rev": "m^3/rad"}
_METRIC_RE = re.compile(  # always fullmatch: "$" would accept a name ending in "\n"
    r"[a-z][a-z0-9_]*?_(" + "|".join(sorted(METRIC_UNITS, key=len, reverse=True)) + r")"
)


def metric_unit(name: str) -> str:
    """Unit of a metric from the longest unit suffix of its name.

    ``"bandwidth_90deg_hz"`` -> ``"Hz"``; ``"pressure_slope_rod_psi_s"`` -> ``"psi/s"`` (not
    ``"s"``: the longest suffix wins).

    Raises
    ------
    ValueError
        The name is not snake_case or has no unit suffix.
    """
    match = _METRIC_RE.fullmatch(name) if isinstance(name, str) else None
    if match is None:
        raise ValueError(f"metric name {name!r} must be snake_case ending in a unit suffix "
                         f"({', '.join(METRIC_UNITS)})")
    return METRIC_UNITS[match.group(1)]


def metric_si_unit(unit: str) -> str | None:
    """The SI unit in which a metric shown in ``unit`` is computed, or None (no conversion)."""
    return _SI_OF_METRIC_UNIT.get(unit)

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
        quantity = registry().Quantity(_PROBE, _unit(unit_text or "dimensionless"))
        if quantity.dimensionality != expected:
            return None, _mismatch(quantity.dimensionality, expected, unit_text)
        converted = (quantity.to_base_units().magnitude if "[" in dimension_or_unit
                     else quantity.m_as(dimension_or_unit))
    except Exception:  # noqa: BLE001 - pint's parser raises many kinds on bad text
        return None, None
    factor = float(converted[1])
    return (factor if np.array_equal(converted, _PROBE * factor) else None), None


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


def convert(value, from_unit: str, to_unit: str):
    """Convert a float or array between two units (offset units such as degF allowed)."""
    factor = _scale(from_unit, to_unit)
    values = np.asarray(value, dtype=float)
    result = values * factor if factor is not None else registry().Quantity(
        values, from_unit).m_as(to_unit)
    return float(result) if np.ndim(result) == 0 else result


_PROBE = np.array([0.0, 1.0, -2.5, 1.0e3, 7.0e-9])


@functools.lru_cache(maxsize=256)
def _scale(from_unit: str, to_unit: str) -> float | None:
    """The factor pint multiplies by between two units, or None where its conversion is not
    a plain product (an offset unit such as degC, a logarithmic one).  pint converts between
    multiplicative units as ``value * factor``, so the product here is its result to the bit;
    a conversion that is anything else fails the probe and goes through pint."""
    return _answer("scale", f"{from_unit}|{to_unit}", (from_unit, to_unit))[0]


def _probed_scale(from_unit: str, to_unit: str) -> tuple:
    converted = registry().Quantity(_PROBE, from_unit).m_as(to_unit)
    factor = float(converted[1])
    return (factor if np.array_equal(converted, _PROBE * factor) else None,)


_units_pint.LEAVES.update(quantity=lambda text, target: _parse(text, target), dims=_dims,
                          scale=_probed_scale, unit=_probed_unit)
_units_pint.PER_VALUE.add("quantity")




def psi_to_pa(value):
    """Pressure [psi] → [Pa]."""
    return convert(value, "psi", "Pa")


def pa_to_psi(value):
    """Pressure [Pa] → [psi]."""
    return convert(value, "Pa", "psi")


def gpm_to_m3_s(value):
    """Flow [US gal/min] → [m³/s]."""
    return convert(value, "gpm", "m^3/s")


def m3_s_to_gpm(value):
    """Flow [m³/s] → [US gal/min]."""
    return convert(value, "m^3/s", "gpm")


def lb_to_kg(value):
    """Mass [lb, pound-mass] → [kg]."""
    return convert(value, "lb", "kg")


def kg_to_lb(value):
    """Mass [kg] → [lb, pound-mass]."""
    return convert(value, "kg", "lb")


def lbf_to_n(value):
    """Force [lbf] → [N]."""
    return convert(value, "lbf", "N")


def n_to_lbf(value):
    """Force [N] → [lbf]."""
    return convert(value, "N", "lbf")


def normalized_to_rad_s(value):
    """Motor speed [normalized, 1.0 = 3000 rpm] → [rad/s]."""
    return convert(value, "normalized", "rad/s")


def rad_s_to_normalized(value):
    """Motor speed [rad/s] → [normalized, 1.0 = 3000 rpm]."""
    return convert(value, "rad/s", "normalized")


def degf_to_degc(value):
    """Temperature [°F] → [°C]."""
    return convert(value, "degF", "degC")


def degc_to_degf(value):
    """Temperature [°C] → [°F]."""
    return convert(value, "degC", "degF")


def motor_friction_to_cylinder(friction_n_s_per_rad, *, area_m2, displacement_m3_rad):
    """Viscous friction per motor speed [N·s/rad] → per cylinder velocity [N·s/m].

    The thesis writes cylinder friction per normalized motor speed ("600 lbs/(unit
    speed)", Fig. 44 text); ``parse_quantity("600 lbf/normalized", "[force]*[time]")``
    gives it per motor speed in N·s/rad.  A cylinder velocity ẋ [m/s] drives the motor of
    the chamber of area A at ω = A·ẋ/k_d (docs/CONTRACTS.md), so F = c_ω·ω = (c_ω·A/k_d)·ẋ.

    Parameters
    ----------
    friction_n_s_per_rad : float
        Friction force per motor shaft speed [N·s/rad].
    area_m2 : float
        Piston area of the chamber whose motor speed the friction refers to [m²].
    displacement_m3_rad : float
        Motor displacement k_d [m³/rad].
    """
    return friction_n_s_per_rad * area_m2 / displacement_m3_rad


def cylinder_friction_to_motor(friction_n_s_m, *, area_m2, displacement_m3_rad):
    """Inverse of :func:`motor_friction_to_cylinder`: [N·s/m] → [N·s/rad]."""
    return friction_n_s_m * displacement_m3_rad / area_m2


def per_normalized_to_cylinder(value, *, area_m2, displacement_m3_rad,
                               nominal_speed_rad_s=NORMALIZED_SPEED_RAD_S):
    """A quantity per normalized rod-motor speed → per cylinder velocity [.../(m/s)].

    The thesis writes its infinite cylinder's friction as "600 lbs/(unit speed)" and its mass
    in the same model units (p. 69): per normalized speed of the rod-side motor.  The cylinder
    velocity at which that motor turns at normalized speed 1.0 is
    ``v_ref = k_d · ω_nom / A`` (continuity, p. 68), so ``k_SI = k_norm / v_ref``.

    Parameters
    ----------
    value : float
        Per normalized speed, e.g. [N/normalized] (friction) or [N·s/normalized] (mass).
    area_m2 : float  the chamber's piston area A [m²]
    displacement_m3_rad : float  motor displacement k_d [m³/rad]
    nominal_speed_rad_s : float  speed of normalized 1.0 [rad/s] (the rig's)
    """
    return value / (displacement_m3_rad * nominal_speed_rad_s / area_m2)


def cylinder_to_per_normalized(value, *, area_m2, displacement_m3_rad,
                               nominal_speed_rad_s=NORMALIZED_SPEED_RAD_S):
    """The inverse of :func:`per_normalized_to_cylinder` (for reports in the thesis's units)."""
    return value * (displacement_m3_rad * nominal_speed_rad_s / area_m2)
