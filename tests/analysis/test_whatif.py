"""What-ifs of the damping analysis: the look-up without its speed input, the summaries."""

import numpy as np
import pytest
from analysis_helpers import linear_scenario

from hilqual.analysis.ensemble import motor_hose_summary, window_models
from hilqual.analysis.whatif import WHAT_IFS, speed_free_tables, what_ifs
from hilqual.rig import calibrated_tables
from hilqual.rig.controllers import lookup_torque



def test_a_speed_free_table_reads_the_operating_speed_at_every_speed(rig):
    """At the map's pressures (between them the floor's clamp is interpolated)."""
    tables = calibrated_tables(rig)
    free = speed_free_tables(tables, 88.2)
    for pressure in tables.pressure_grid[[1, 3, 7]]:
        expected = lookup_torque(tables, pressure, 88.2, 40.0)
        for speed in (-100.0, 0.0, 30.0, 150.0):
            np.testing.assert_allclose(lookup_torque(free, pressure, speed, 40.0), expected, rtol=1e-12)


def test_the_nominal_what_if_is_the_window_summary(linear_rig, linear_tables):
    scenario = linear_scenario(linear_rig)
    found = what_ifs(linear_rig, scenario, 0.3, "a", tables=linear_tables, samples=2, window_s=0.01,
                     questions=WHAT_IFS[:1])
    direct = motor_hose_summary(window_models(linear_rig, scenario, 0.3, tables=linear_tables, samples=2,
                                              window_s=0.01).models, "a")
    assert found["nominal"].median_damping_ratio == pytest.approx(direct.median_damping_ratio, rel=1e-12)


def test_every_what_if_builds_a_valid_rig(rig):
    """Each question's overrides pass the rig file's own validation."""
    from hilqual.rig import Scenario

    scenario = Scenario(1.0, pressure_design="P3")
    for question in WHAT_IFS:
        overrides = question.overrides(rig, scenario)
        if overrides:
            rig.with_overrides(overrides)
