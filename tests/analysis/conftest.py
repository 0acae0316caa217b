"""Fixtures of the analysis tests: a purely linear rig, loaded once (the thesis rig is the
session-wide ``rig`` of tests/conftest.py)."""

import pytest
from analysis_helpers import LINEAR_OVERRIDES

from hilqual.rig import load_rig
from hilqual.rig.scenario import nominal_tables


@pytest.fixture(scope="session")
def linear_rig():
    return load_rig(None, LINEAR_OVERRIDES)


@pytest.fixture(scope="session")
def linear_tables(linear_rig):
    return nominal_tables(linear_rig)  # open-loop torque: no table is read
