"""Test-session settings and fixtures shared by every test folder.

``rig``: the thesis rig (reference_data/rigs/gatech-2005.toml), loaded once per session
(:class:`hilqual.rig.RigParameters` is frozen: no test can change it for the next).

In CI (``CI`` set, as .ci/run runs) hypothesis is derandomized: the same examples every run,
so a submission's CI result does not depend on luck; locally it explores new examples.
"""

import os

import pytest
from hypothesis import settings

from hilqual.rig import load_rig

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.fixture(scope="session")
def rig():
    return load_rig()
