"""Names of the trace contract (docs/CONTRACTS.md) that light modules need without loading
pandas or the rig: the command line's defaults, the report's reader, and the one table of the
trace columns' unit suffixes.

A trace column is snake_case with its unit as suffix (``pressure_a_pa`` [Pa],
``speed_meas_a_rad_s`` [rad/s]).  :data:`COLUMN_SUFFIXES` says, per suffix, the SI unit of
the values (pint's spelling, for :mod:`hilqual.units`), how that unit is written for a reader
(``N·m``, ``m³/s``), and what the report calls the quantity and in which unit it shows it (a
pressure in psi, a speed normalized, a flow in gpm).  Every reader of a suffix reads this
table: :func:`column_unit` (trace files, adapters, baselines, reference traces),
:func:`hilqual.metrics.by_kind.unit_of` and the report's axes (:mod:`hilqual.report.plots`).
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["TIME_COLUMN", "ColumnSuffix", "COLUMN_SUFFIXES", "column_suffix", "column_unit"]

#: the time column of every trace [s], first in the table
TIME_COLUMN = "time_s"


class ColumnSuffix(NamedTuple):
    """One unit suffix of the trace columns.

    Attributes
    ----------
    suffix : str
        The end of the column's name, with its underscore (``"_pa"``).
    unit : str
        The SI unit of the column's values, pint's spelling (``"Pa"``, ``"N*m"``).
    symbol : str
        The same unit written for a reader (``"Pa"``, ``"N·m"``, ``"m³/s"``; ``""``: none).
    quantity : str or None
        What the report's axes call the quantity (``"pressure"``); None: the report labels
        such a column by its name.
    shown : str or None
        The unit the report shows the values in when it is not the SI one (pint's spelling:
        ``"psi"``, ``"normalized"``, ``"gpm"``); None: shown in SI, as ``symbol``.
    """

    suffix: str
    unit: str
    symbol: str
    quantity: str | None = None
    shown: str | None = None


#: Every unit suffix of the trace columns (docs/CONTRACTS.md).
COLUMN_SUFFIXES = (
    ColumnSuffix("_m3_s", "m^3/s", "m³/s", "flow", "gpm"),
    ColumnSuffix("_rad_s", "rad/s", "rad/s", "speed", "normalized"),
    ColumnSuffix("_m_s2", "m/s^2", "m/s²"),
    ColumnSuffix("_m_s", "m/s", "m/s", "velocity"),
    ColumnSuffix("_pa", "Pa", "Pa", "pressure", "psi"),
    ColumnSuffix("_nm", "N*m", "N·m", "torque"),
    ColumnSuffix("_rad", "rad", "rad", "angle"),
    ColumnSuffix("_v", "V", "V", "valve command"),
    ColumnSuffix("_c", "degC", "°C", "temperature"),
    ColumnSuffix("_s", "s", "s"),
    ColumnSuffix("_m", "m", "m", "position"),
    ColumnSuffix("_n", "N", "N", "force"),
    ColumnSuffix("_flag", "dimensionless", ""),
)
#: the table longest suffix first: a name's longest suffix names its unit (``_rad_s``, not ``_s``)
_LONGEST_FIRST = sorted(COLUMN_SUFFIXES, key=lambda entry: len(entry.suffix), reverse=True)
#: columns without a unit suffix, dimensionless (the spool position −1…1, the Moog command)
_DIMENSIONLESS_COLUMNS = ("spool_pos", "moog_cmd")


def column_suffix(column: str) -> ColumnSuffix | None:
    """The entry of :data:`COLUMN_SUFFIXES` of a column's name (its longest suffix), or None.

    >>> column_suffix("pressure_a_pa").shown, column_suffix("env_boom_angle_rad").unit
    ('psi', 'rad')
    """
    for entry in _LONGEST_FIRST:
        if column.endswith(entry.suffix):
            return entry
    return None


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
    entry = column_suffix(column)
    if entry is None:
        raise ValueError(f"trace column {column!r} has no unit suffix (docs/CONTRACTS.md)")
    return entry.unit
