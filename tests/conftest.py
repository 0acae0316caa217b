"""Test-session settings and fixtures shared by every test folder.

``rig``: the thesis rig (reference_data/rigs/gatech-2005.toml), loaded once per session
(:class:`hilqual.rig.RigParameters` is frozen: no test can change it for the next).

In CI (``CI`` set, as .ci/run runs) hypothesis is derandomized: the same examples every run,
so a submission's CI result does not depend on luck; locally it explores new examples.

The session's header names the optional system packages that are missing (the tests needing
them skip, saying so; .ci/install-system-deps installs them).

A session started in the background of a non-interactive shell (``pytest &`` in a script)
inherits SIGINT ignored (POSIX), and Python then makes no KeyboardInterrupt of it: the Ctrl-C
tests get the interactive disposition back, for this process and the command lines it starts.
"""

import ctypes.util
import os
import shutil
import signal

import pytest
from hypothesis import settings

from hilqual.rig import load_rig

if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


#: Debian package -> how its presence is found
_OPTIONAL_SYSTEM_PACKAGES = {
    "libharfbuzz-subset0": lambda: ctypes.util.find_library("harfbuzz-subset"),
    "chromium": lambda: any(map(shutil.which, ("chromium", "chromium-browser",
                                                "google-chrome"))),
    "poppler-utils": lambda: shutil.which("pdftotext"),
}


def pytest_report_header(config):
    missing = [name for name, found in _OPTIONAL_SYSTEM_PACKAGES.items() if not found()]
    if not missing:
        return None
    return (f"optional system packages not installed: {', '.join(missing)} (the tests that "
            "need them skip; report.pdf's fonts are subset by fontTools without "
            "libharfbuzz-subset0; .ci/install-system-deps installs them)")


@pytest.fixture(scope="session")
def rig():
    return load_rig()
