"""Units at the edges: one pint registry for hilqual, SI floats inside.

Values written by people (catalogue entries, rig files, figures) carry their unit as a
string -- ``"300 psi"``, ``"2.1 gpm"``, ``"0.1 normalized"``, ``"30 degC"`` -- and are parsed
once, here (:func:`quantity_problem`, :func:`parse_quantity`; :mod:`hilqual._quantities`),
into plain floats in SI.  Physics code never converts units.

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
from hilqual._quantities import (PROBE, magnitude_in, parse_any_quantity,
                                 parse_quantity, plain_factor, quantity_problem,
                                 texts_answered_alone)
from hilqual._units_pint import answer as _answer
from hilqual._units_pint import magnitude_as, registry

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

def convert(value, from_unit: str, to_unit: str):
    """Convert a float or array between two units (offset units such as degF allowed)."""
    factor = _scale(from_unit, to_unit)
    values = np.asarray(value, dtype=float)
    result = values * factor if factor is not None else registry().Quantity(
        values, from_unit).m_as(to_unit)
    return float(result) if np.ndim(result) == 0 else result


@functools.lru_cache(maxsize=256)
def _scale(from_unit: str, to_unit: str) -> float | None:
    """The factor pint multiplies by between two units, or None where its conversion is not
    a plain product (an offset unit such as degC, a logarithmic one).  pint converts between
    multiplicative units as ``value * factor``, so the product here is its result to the bit;
    a conversion that is anything else fails the probe and goes through pint."""
    return _answer("scale", f"{from_unit}|{to_unit}", (from_unit, to_unit))[0]


def _probed_scale(from_unit: str, to_unit: str) -> tuple:
    return (plain_factor(registry().Quantity(PROBE, from_unit).m_as(to_unit)),)


_units_pint.LEAVES.update(scale=_probed_scale)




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
