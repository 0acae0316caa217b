"""The ``hilqual`` command line (and pytest) for the end-to-end tests, each call in a process
of its own.

A fresh interpreter per call (``python -m hilqual.cli``) spends most of a short command's
time importing numpy, scipy, pandas, pint, numba and matplotlib and loading the compiled
engine.  Each test process therefore starts one *server*: a fresh interpreter (never
anything a test made in it, no FMU loaded, no thread) that imports those once, loads the
engines, and then forks one child per call.  The child gets the call's working folder,
environment, standard streams (files), ``sys.argv`` and signal dispositions, runs
``hilqual.cli.main``, its exit handlers, and exits with the command's code, as
``python -m hilqual.cli`` does.

A call whose environment differs from the server's in what is read at import (the cache
folder, numba's and Python's own settings) runs in a fresh interpreter instead, as does every
call with ``$HILQUAL_TESTS_FRESH_INTERPRETER`` set.

The server reads one JSON request per line on its standard input and answers on its
standard output with the child's pid, then its exit status.
"""

from __future__ import annotations

import atexit
import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time

__all__ = ["hilqual", "pytest", "FRESH"]

#: set to run every command line in a fresh interpreter
FRESH = "HILQUAL_TESTS_FRESH_INTERPRETER"

#: what the server imports before its first fork (what most commands import when they run)
PRELOAD = ("pytest", "hilqual.cli", "hilqual.cli.run_suite", "hilqual.suite.session", "hilqual.report",
           "hilqual.report.content", "hilqual.report.html", "hilqual.adapters",
           "hilqual.sweep", "scipy.signal", "matplotlib.figure", "matplotlib.backends.backend_agg")
#: the motor rig's engine (with its environments) compiled and the thesis rig calibrated; the
#: servo-valve rig's engine (each a script: tests/conftest.py runs them in the background on a
#: fresh checkout)
ENGINES = ("from hilqual.adapters import make_adapter; make_adapter(None).prepare()",
           "from hilqual.adapters import make_adapter; make_adapter('servo-valve-ramden').prepare()")
#: what the server prepares: pint's unit registry (built on first use; a command whose unit
#: texts the cache folder's memo does not know builds it) and the engines
PREPARE = ("from hilqual.units import registry; registry()", *ENGINES)
#: environment variables read at import: a call that changes one needs a fresh interpreter
_IMPORT_TIME = ("HILQUAL_CACHE_DIR", "NUMBA_", "PYTHON", "MPL", "OMP_", "HOME")


def hilqual(*args, cwd, timeout=300, env=None) -> subprocess.CompletedProcess:
    """``hilqual ARGS`` in ``cwd`` with ``CI=1`` and ``env`` added; its exit code and text."""
    return _call("hilqual.cli", args, cwd, timeout, env)


def pytest(*args, cwd, timeout=300, env=None) -> subprocess.CompletedProcess:
    """``python -m pytest ARGS`` in ``cwd`` with ``CI=1`` and ``env`` added."""
    return _call("pytest", args, cwd, timeout, env)


def _call(module, args, cwd, timeout, env) -> subprocess.CompletedProcess:
    argv = [str(a) for a in args]
    full_env = {**os.environ, "CI": "1", **(env or {})}
    if os.environ.get(FRESH) or _changes_import_time(full_env):
        return subprocess.run([sys.executable, "-m", module, *argv], cwd=cwd,
                              capture_output=True, text=True, timeout=timeout, env=full_env)
    with _lock:
        return _Server.get().call(module, argv, str(cwd), full_env, timeout)


_lock = threading.Lock()


def _changes_import_time(env) -> bool:
    def settings(mapping):
        return {k: v for k, v in mapping.items() if k.startswith(_IMPORT_TIME)}
    return settings(env) != settings(os.environ)


class _Server:
    """The test process's server (module doc), started at its first call."""

    _running: _Server | None = None

    @classmethod
    def get(cls) -> _Server:
        if cls._running is None or cls._running.process.poll() is not None:
            cls._running = cls()
            atexit.register(cls._running.stop)
        return cls._running

    def __init__(self):
        self.errors = tempfile.TemporaryFile()   # the server's own (its imports')
        self.process = subprocess.Popen(
            [sys.executable, __file__], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=self.errors, bufsize=0, env={**os.environ, "CI": "1"})
        self.received = b""   # what the server answered and is not read yet

    def call(self, module, argv, cwd, env, timeout) -> subprocess.CompletedProcess:
        with (tempfile.NamedTemporaryFile(prefix="hilqual-out-") as out,
              tempfile.NamedTemporaryFile(prefix="hilqual-err-") as err):
            request = {"module": module, "argv": argv, "cwd": cwd, "env": env,
                       "out": out.name, "err": err.name}
            self.process.stdin.write(json.dumps(request).encode() + b"\n")
            pid = self._answer(None)["pid"]
            try:
                code = self._answer(time.monotonic() + timeout)["code"]
            except subprocess.TimeoutExpired:
                os.kill(pid, signal.SIGKILL)
                self._answer(None)
                raise subprocess.TimeoutExpired([module, *argv], timeout) from None
            out.seek(0)
            err.seek(0)
            return subprocess.CompletedProcess(
                [sys.executable, "-m", module, *argv], code, out.read().decode("utf-8", "replace"),
                err.read().decode("utf-8", "replace"))

    def _answer(self, deadline):
        """The server's next answer, by ``deadline`` (``time.monotonic``; None: no limit)."""
        fd = self.process.stdout.fileno()
        while b"\n" not in self.received:
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and (left <= 0 or not select.select([fd], [], [], left)[0]):
                raise subprocess.TimeoutExpired("hilqual", 0)
            chunk = os.read(fd, 65536)
            if not chunk:
                self.errors.seek(0)
                said = self.errors.read().decode("utf-8", "replace")[-4000:]
                raise RuntimeError(f"the tests' command-line server (tests/cliserver.py) "
                                   f"ended:\n{said}")
            self.received += chunk
        line, self.received = self.received.split(b"\n", 1)
        return json.loads(line)

    def stop(self):
        if self.process.poll() is None:
            self.process.stdin.close()
            self.process.wait()


# -- the server's side ------------------------------------------------------------------------

def _serve():
    requests = os.fdopen(os.dup(0), "r", encoding="utf-8")
    answers = os.fdopen(os.dup(1), "w", encoding="utf-8", buffering=1)
    null = os.open(os.devnull, os.O_RDWR)
    for number in (0, 1):   # what the imports print must not reach the answers
        os.dup2(null, number)
    import importlib

    for module in PRELOAD:
        importlib.import_module(module)
    for script in PREPARE:
        exec(compile(script, "<prepare>", "exec"), {})  # noqa: S102 - the constant above
    if threading.active_count() != 1:   # a fork copies only the forking thread
        raise RuntimeError(f"threads after the imports: {threading.enumerate()}")
    for line in requests:
        request = json.loads(line)
        pid = os.fork()
        if pid == 0:
            requests.close()
            answers.close()
            os._exit(_child(request))
        answers.write(json.dumps({"pid": pid}) + "\n")
        _, status = os.waitpid(pid, 0)
        answers.write(json.dumps({"code": os.waitstatus_to_exitcode(status)}) + "\n")


def _child(request) -> int:
    """In the forked child: the command's exit code, run as ``python -m MODULE`` runs it."""
    import atexit as exits
    import io
    import traceback

    import weakref

    # what the server made is its own: a finalizer of an object inherited from it (a temporary
    # folder) must not run when this child exits
    for finalizer in list(weakref.finalize._registry):  # noqa: SLF001 - no public listing
        finalizer.detach()
    code = 1
    try:
        os.chdir(request["cwd"])
        sys.path[0] = os.getcwd()   # as ``python -m`` puts it
        os.environ.clear()
        os.environ.update(request["env"])
        for number, name in ((1, request["out"]), (2, request["err"])):
            fd = os.open(name, os.O_WRONLY)
            os.dup2(fd, number)
            os.close(fd)
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)
        os.close(null)
        sys.stdin = io.TextIOWrapper(os.fdopen(0, "rb", closefd=False), encoding="utf-8")
        sys.stdout = io.TextIOWrapper(os.fdopen(1, "wb", closefd=False), encoding="utf-8",
                                      line_buffering=True)
        sys.stderr = io.TextIOWrapper(os.fdopen(2, "wb", closefd=False), encoding="utf-8",
                                      errors="backslashreplace", line_buffering=True)
        sys.argv = [request["module"], *request["argv"]]
        signal.signal(signal.SIGINT, signal.default_int_handler)
        for number in (signal.SIGTERM, signal.SIGHUP):
            signal.signal(number, signal.SIG_DFL)
        for number in (signal.SIGPIPE, signal.SIGXFSZ):   # as Python's start-up sets them
            signal.signal(number, signal.SIG_IGN)
        if request["module"] == "pytest":
            import pytest as module

            code = int(module.main(request["argv"]))
        else:
            from hilqual.cli import main

            code = main(request["argv"])
    except SystemExit as exc:  # argparse's usage errors and --help
        if exc.code is None or isinstance(exc.code, int):
            code = exc.code or 0
        else:
            print(exc.code, file=sys.stderr)
    except BaseException:  # noqa: BLE001 - an uncaught error: its traceback, exit 1
        traceback.print_exc()
    try:
        exits._run_exitfuncs()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:  # noqa: BLE001
                pass
    return code if isinstance(code, int) else 1


if __name__ == "__main__":
    _serve()
