"""Helpers the suite tests import by a name no other test folder uses (pytest prepend mode)."""

import io
import os
import signal
import subprocess
import sys
import tempfile
import time
import traceback
import weakref
from pathlib import Path

#: the small test catalogues and figure files of the suite tests
DATA = Path(__file__).parent / "data"

#: set to run each command line in a fresh interpreter (``python -m hilqual.cli``) instead of
#: a fork of the test process
FRESH = "HILQUAL_TESTS_FRESH_INTERPRETER"


def hilqual(*args, cwd, timeout=300, env=None):
    """Run the command line ``hilqual ARGS`` in ``cwd``; returns the CompletedProcess.

    The command runs in a child process forked from this one (the libraries are loaded once
    per test process, not once per command: most of a short command's cost), with its own
    working folder, environment, standard streams and exit code, as ``python -m hilqual.cli``
    would give them; with ``$HILQUAL_TESTS_FRESH_INTERPRETER`` set, in a fresh interpreter.
    """
    argv = [str(a) for a in args]
    full_env = {**os.environ, "CI": "1", **(env or {})}
    if os.environ.get(FRESH):
        return subprocess.run([sys.executable, "-m", "hilqual.cli", *argv], cwd=cwd,
                              capture_output=True, text=True, timeout=timeout, env=full_env)
    return _forked(argv, cwd, full_env, timeout)


def _child(argv, cwd, env, out, err) -> int:
    """In the forked child: the command line's exit code, run as a fresh process runs it."""
    # What the test process made is its own: a finalizer of an object inherited from it (an
    # unzipped FMU's folder, a temporary folder) must not run here when the object is dropped
    for finalizer in list(weakref.finalize._registry):  # noqa: SLF001 - no public listing
        finalizer.detach()
    os.chdir(cwd)
    os.environ.clear()
    os.environ.update(env)
    for number, file in ((1, out), (2, err)):
        os.dup2(file.fileno(), number)
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    sys.stdin = io.TextIOWrapper(os.fdopen(0, "rb", closefd=False), encoding="utf-8")
    sys.stdout = io.TextIOWrapper(os.fdopen(1, "wb", closefd=False), encoding="utf-8",
                                  line_buffering=True)
    sys.stderr = io.TextIOWrapper(os.fdopen(2, "wb", closefd=False), encoding="utf-8",
                                  errors="backslashreplace", line_buffering=True)
    sys.argv = ["hilqual", *argv]
    signal.signal(signal.SIGINT, signal.default_int_handler)
    for number in (signal.SIGTERM, signal.SIGHUP, signal.SIGPIPE):
        signal.signal(number, signal.SIG_DFL)
    from hilqual.cli import main

    try:
        return main(argv)
    except SystemExit as exc:  # argparse's usage errors and --help
        if exc.code is None or isinstance(exc.code, int):
            return exc.code or 0
        print(exc.code, file=sys.stderr)
        return 1


def _forked(argv, cwd, env, timeout):
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        pid = os.fork()
        if pid == 0:  # the child never returns into the test process
            code = 1
            try:
                code = _child(argv, cwd, env, out, err)
            except BaseException:  # noqa: BLE001 - an uncaught error: its traceback, exit 1
                traceback.print_exc()
            finally:
                for stream in (sys.stdout, sys.stderr):
                    try:
                        stream.flush()
                    except Exception:  # noqa: BLE001
                        pass
                os._exit(code if isinstance(code, int) else 1)
        returncode = _wait(pid, timeout, argv)
        out.seek(0)
        err.seek(0)
        return subprocess.CompletedProcess(
            ["hilqual", *argv], returncode, out.read().decode("utf-8", "replace"),
            err.read().decode("utf-8", "replace"))


def _wait(pid, timeout, argv) -> int:
    deadline = time.monotonic() + timeout
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status)
        if time.monotonic() > deadline:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            raise subprocess.TimeoutExpired(["hilqual", *argv], timeout)
        time.sleep(0.005)
