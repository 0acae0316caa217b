"""Test-session settings and fixtures shared by every test folder.

``rig``: the thesis rig (reference_data/rigs/gatech-2005.toml), loaded once per session
(:class:`hilqual.rig.RigParameters` is frozen: no test can change it for the next).
``built_once``: an expensive read-only input (a run folder, a rendered report, an FMU) built
once per test session, also when pytest-xdist runs the tests in several worker processes.

The tests run in parallel by default (``-n auto`` in pyproject's addopts: one pytest-xdist
worker per core); ``-n 0`` runs them in this process, one after the other.

In CI (``CI`` set, as .ci/run runs) hypothesis is derandomized: the same examples every run,
so a submission's CI result does not depend on luck; locally it explores new examples.

A run that finds the engines not yet compiled for this checkout (numba caches them by the source
file's path: a fresh clone compiles) or the thesis rig not yet calibrated starts two
background processes that compile and calibrate while the tests are collected, holding a lock;
every process that runs tests waits for it before its first test (no two workers compile the
same engine, and every command line a test starts finds the cache warm).

The test files known to take longest run first, the longest first (pytest-xdist's worksteal
hands each worker a contiguous share and a worker that is done takes the other's last tests:
a long test started last would keep one worker busy while the other has nothing left).

The session's header names the optional system packages that are missing (the tests needing
them skip, saying so; .ci/install-system-deps installs them).

A session started in the background of a non-interactive shell (``pytest &`` in a script)
inherits SIGINT ignored (POSIX), and Python then makes no KeyboardInterrupt of it: the Ctrl-C
tests get the interactive disposition back, for this process and the command lines it starts.
The command lines' text is read at 100 columns (``COLUMNS``), the width of a pipe.
"""

import ctypes
import fcntl
import hashlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import settings

from cliserver import ENGINES
from hilqual.rig import load_rig

if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
# the command line wraps its text to the screen (hilqual.suite.screen): the tests read it at
# the width of a pipe, whatever the terminal (or a pytest-xdist worker) says
os.environ["COLUMNS"] = "100"

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


#: Debian package -> how its presence is found
_OPTIONAL_SYSTEM_PACKAGES = {
    "libharfbuzz-subset0": lambda: _loads("libharfbuzz-subset.so.0"),
    "chromium": lambda: any(map(shutil.which, ("chromium", "chromium-browser",
                                                "google-chrome"))),
    "poppler-utils": lambda: shutil.which("pdftotext"),
}


def _loads(library: str) -> bool:
    try:
        ctypes.CDLL(library)
    except OSError:
        return False
    return True


def pytest_report_header(config):
    missing = [name for name, found in _OPTIONAL_SYSTEM_PACKAGES.items() if not found()]
    if not missing:
        return None
    return (f"optional system packages not installed: {', '.join(missing)} (the tests that "
            "need them skip; report.pdf's fonts are subset by fontTools without "
            "libharfbuzz-subset0; .ci/install-system-deps installs them)")


#: names the background processes' lock file (inherited by pytest-xdist's workers)
_WARMUP_LOCK = "HILQUAL_TESTS_WARMUP_LOCK"
#: what the background processes run, one each (in parallel)
_WARMUPS = ENGINES


def _engine_cached() -> bool:
    """Both engines compiled for this checkout and the thesis rig calibrated, on disk."""
    import hilqual.rig.engine
    import hilqual.servovalve.engine
    from hilqual._jit_cache import cache_root, source_hash

    folder = cache_root() / f"numba-{source_hash()}"
    for module in (hilqual.rig.engine, hilqual.servovalve.engine):
        source = Path(module.__file__).resolve()
        sub = f"{source.parent.name}_{hashlib.sha1(str(source.parent).encode()).hexdigest()}"
        if not any((folder / sub).glob(f"{source.stem}.*.nbi")):
            return False
    key = f"{load_rig().sha256[:16]}-{source_hash()}"
    return (cache_root() / "calibration" / f"tables-{key}.npz").is_file()


def pytest_sessionstart(session):
    """Start the background compilation (module doc) in the process that starts the workers."""
    if (os.environ.get("PYTEST_XDIST_WORKER") or _WARMUP_LOCK in os.environ
            or session.config.option.collectonly or _engine_cached()):
        return
    import hilqual

    handle, path = tempfile.mkstemp(prefix="hilqual-tests-warmup-", suffix=".lock")
    fcntl.flock(handle, fcntl.LOCK_EX)   # held by the children (inherited) until both end
    for script in _WARMUPS:   # from the checkout whose hilqual the tests import
        _warmup.append(subprocess.Popen(
            [sys.executable, "-c", script], pass_fds=(handle,), stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            cwd=Path(hilqual.__file__).resolve().parents[1]))
    os.close(handle)
    os.environ[_WARMUP_LOCK] = path


_warmup: list = []  # the background processes this process started


def pytest_unconfigure(config):
    for process in _warmup:
        process.wait()
    if _warmup:
        os.unlink(os.environ.pop(_WARMUP_LOCK))


@pytest.hookimpl(tryfirst=True)
def pytest_runtestloop(session):
    """Before the first test of a process that runs tests: wait for the background
    compilation (its errors are the tests' to show)."""
    path = os.environ.get(_WARMUP_LOCK)
    if path is None or session.config.pluginmanager.hasplugin("dsession"):
        return
    with open(path) as lock:
        fcntl.flock(lock, fcntl.LOCK_SH)


#: test files by how long they take, the longest first (measured; a file not listed runs
#: after these, in collection order)
SLOW_FIRST = (
    "tests/identify/test_synthetic_recovery.py",
    "tests/plugin/test_plugin_e2e.py",
    "tests/rig/test_rig_numerics.py",
    "tests/identify/test_runs.py",
    "tests/compare/test_compare.py",
    "tests/envelope/test_envelope.py",
    "tests/test_structure.py",
    "tests/suite/test_suite_linear.py",
    "tests/suite/test_suite_regression.py",
    "tests/suite/test_suite_determinism.py",
    "tests/report/test_report_cli.py",
    "tests/report/test_report_linear.py",
    "tests/report/test_report_pdfparts.py",
    "tests/adapters/test_e2e_fmu_suite.py",
    "tests/analysis/test_damping_floor.py",
    "tests/rig/test_rig_invariants.py",
)


def pytest_collection_modifyitems(items):
    """The files of :data:`SLOW_FIRST` first, in its order (module doc); each file's tests
    keep their order."""
    rank = {path: n for n, path in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(item.nodeid.split("::", 1)[0], len(rank)))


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


@pytest.fixture
def no_simulation(monkeypatch):
    """Reaching a calibration, a task or an executor fails the test: the error must be found
    before any of them."""
    def forbidden(*args, **kwargs):
        raise AssertionError("simulation reached: the input error was not found first")

    import hilqual.executors
    import hilqual.rig
    import hilqual.suite.runner

    monkeypatch.setattr(hilqual.suite.runner, "prepare_rig", forbidden)
    monkeypatch.setattr(hilqual.suite.runner, "run_task", forbidden)
    monkeypatch.setattr(hilqual.rig, "calibrated_tables", forbidden)
    monkeypatch.setattr(hilqual.executors, "make_executor", forbidden)
