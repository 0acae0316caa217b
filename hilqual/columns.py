"""Names of the trace contract (docs/CONTRACTS.md) that light modules need without loading
pandas or the rig: the command line's defaults, the report's reader."""

from __future__ import annotations

__all__ = ["TIME_COLUMN", "column_unit"]

#: the time column of every trace [s], first in the table
TIME_COLUMN = "time_s"

# Trace-column suffix -> SI unit (docs/CONTRACTS.md: snake_case with a unit suffix),
# longest suffix first so that ``_rad_s`` wins over ``_s``.
_SUFFIX_UNITS = (
    ("_m3_s", "m^3/s"), ("_rad_s", "rad/s"), ("_m_s2", "m/s^2"), ("_m_s", "m/s"),
    ("_pa", "Pa"), ("_nm", "N*m"), ("_rad", "rad"), ("_v", "V"), ("_c", "degC"),
    ("_s", "s"), ("_m", "m"), ("_n", "N"), ("_flag", "dimensionless"),
)
_DIMENSIONLESS_COLUMNS = ("spool_pos", "moog_cmd")


def column_unit(column: str) -> str:
    """SI unit (pint spelling) of a trace column from its name's suffix (docs/CONTRACTS.md).

    >>> column_unit("speed_meas_a_rad_s"), column_unit("pressure_a_pa"), column_unit("moog_cmd")
    ('rad/s', 'Pa', 'dimensionless')

    Raises
    ------
    ValueError
        A name without a known unit suffix.
    """
    if column in _DIMENSIONLESS_COLUMNS:
        return "dimensionless"
    for suffix, unit in _SUFFIX_UNITS:
        if column.endswith(suffix):
            return unit
    raise ValueError(f"trace column {column!r} has no unit suffix (docs/CONTRACTS.md)")
