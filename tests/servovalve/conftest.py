"""Shared fixtures of the servo-valve rig tests: the rig, loaded once per session."""

import pytest

from hilqual.servovalve import load_servo_rig


@pytest.fixture(scope="session")
def servo_rig():
    return load_servo_rig("servo-valve-ramden")
