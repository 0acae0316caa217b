"""The one table of the trace columns' unit suffixes (hilqual.columns) and what reads it: the
trace contract's units, ``hilqual analyze``'s metric units, the report's axes."""

import pytest

from hilqual.metrics.by_kind import unit_of
from hilqual.columns import COLUMN_SUFFIXES, column_suffix, column_unit
from hilqual.units import ureg


def test_every_suffix_once_with_an_si_unit_and_a_shown_unit_of_its_dimension():
    suffixes = [entry.suffix for entry in COLUMN_SUFFIXES]
    assert len(set(suffixes)) == len(suffixes)
    for entry in COLUMN_SUFFIXES:
        si = ureg.Unit(entry.unit)
        if entry.shown is not None:
            assert ureg.Unit(entry.shown).dimensionality == si.dimensionality, entry


@pytest.mark.parametrize("column, suffix", [
    ("speed_a_rad_s", "_rad_s"), ("env_acceleration_m_s2", "_m_s2"), ("env_velocity_m_s", "_m_s"),
    ("flow_a_m3_s", "_m3_s"), ("time_s", "_s"), ("env_boom_angle_rad", "_rad")])
def test_the_longest_suffix_names_the_unit(column, suffix):
    assert column_suffix(column).suffix == suffix
    assert column_unit(column) == column_suffix(column).unit


@pytest.mark.parametrize("column, unit", [
    ("pressure_a_pa", "Pa"), ("torque_a_nm", "N·m"), ("flow_a_m3_s", "m³/s"), ("oil_temp_c", "°C"),
    ("pressure_rod_psi", "psi"), ("env_boom_angle_rad", "rad"), ("env_cylinder_force_n", "N"),
    ("env_acceleration_m_s2", "m/s²"), ("time_s", ""), ("spool_pos", ""), ("colour", "")])
def test_analyze_writes_the_unit_of_the_suffix(column, unit):
    assert unit_of(column) == unit
