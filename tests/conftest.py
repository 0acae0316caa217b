"""Test-session settings and fixtures shared by every test folder.

``rig``: the thesis rig (reference_data/rigs/gatech-2005.toml), loaded once per session
(:class:`hilqual.rig.RigParameters` is frozen: no test can change it for the next).
``built_once``: an expensive read-only input (a run folder, a rendered report, an FMU) built
once per test session, also when pytest-xdist runs the tests in several worker processes.

The tests run in parallel by default (``-n auto`` in pyproject's addopts: one pytest-xdist
worker per core); ``-n 0`` runs them in this process, one after the other.

In CI (``CI`` set, as .ci/run runs) hypothesis is derandomized: the same examples every run,
so a submission's CI result does not depend on luck; locally it explores new examples.
"""

import fcntl
import os
import shutil

import pytest
from hypothesis import settings

from hilqual.rig import load_rig

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.fixture(scope="session")
def rig():
    return load_rig()


@pytest.fixture(scope="session")
def built_once(tmp_path_factory):
    """``built_once(name, build) -> folder``: ``build(folder)`` run once per test session.

    Under pytest-xdist the workers share the session's base folder: the first worker that
    asks for ``name`` builds it while holding a lock, the others wait for it and get the same
    folder.  A build that raises leaves no mark (the next request builds again).  The folder
    is shared: tests read it and write elsewhere.
    """
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent   # the run's base folder, shared by the workers

    def once(name: str, build) -> "os.PathLike":
        folder = root / f"built-once-{name}"
        with open(root / f"built-once-{name}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            if not (folder / ".built").is_file():
                shutil.rmtree(folder, ignore_errors=True)
                folder.mkdir()
                build(folder)
                (folder / ".built").write_text("", encoding="utf-8")
        return folder

    return once
