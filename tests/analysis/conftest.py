"""Fixtures of the analysis tests: the thesis rig and a purely linear rig, loaded once."""

import pytest
from analysis_helpers import LINEAR_OVERRIDES

from hilqual.rig import load_rig
from hilqual.rig.simulate import nominal_tables


@pytest.fixture(scope="session")
def rig():
    return load_rig()


@pytest.fixture(scope="session")
def linear_rig():
    return load_rig(None, LINEAR_OVERRIDES)


@pytest.fixture(scope="session")
def linear_tables(linear_rig):
    return nominal_tables(linear_rig)  # open-loop torque: no table is read
