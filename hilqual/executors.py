"""Where runs happen: in this process, a local process pool, or a Dask cluster.

The one executor layer of the suite (an experiment at a sweep point and a seed), sweeps (a
sample) and identification (an evaluation).  Every executor is used the same way:
:meth:`imap_unordered` takes the shared context and an iterator of items and yields results
as they finish, with at most ``window`` items in flight, so a 100 000-sample sweep holds
~``window`` futures, never all of them.  Results do not depend on the executor: each item
carries its own seeds and the workers run the same function.

- :class:`InlineExecutor` — ``--jobs 1``: no pool, no pickling.
- :class:`LocalPoolExecutor` — ``--jobs N``: :class:`concurrent.futures.ProcessPoolExecutor`
  (fork on POSIX: the workers inherit the compiled engine).  Its workers die with their
  parent: on Linux each asks the kernel for SIGKILL when the parent goes
  (``prctl(PR_SET_PDEATHSIG)``), so ``kill -9`` of a ``--jobs 2`` run or sweep leaves no
  worker computing on for minutes; elsewhere a watchdog thread in each worker ends it when
  its parent process has gone.
- :class:`DaskExecutor` — ``--scheduler tcp://host:port`` or ``$HILQUAL_DASK_SCHEDULER``:
  a running ``distributed`` scheduler (``dask scheduler`` / ``dask worker``, a
  ``LocalCluster``, a cluster manager).  Workers need hilqual installed and the catalogue
  files at the same paths (a shared checkout); the nominal rig's tables travel with the
  tasks, so workers never calibrate.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import socket
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Callable, Iterable, Iterator

from hilqual.errors import InputError
from hilqual.limits import MAX_JOBS, check_count

__all__ = ["InlineExecutor", "LocalPoolExecutor", "DaskExecutor", "make_executor",
           "SCHEDULER_ENV", "per_run", "forget_run", "MAX_JOBS", "check_jobs",
           "check_scheduler_address"]

#: Environment variable naming the Dask scheduler when ``--scheduler`` is not given.
SCHEDULER_ENV = "HILQUAL_DASK_SCHEDULER"

#: address schemes of Dask's ``distributed`` communications
_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def check_jobs(jobs: int, key: str = "--jobs") -> None:
    """``jobs`` is 1 to :data:`~hilqual.limits.MAX_JOBS` worker processes, or an InputError
    naming ``key``."""
    check_count(jobs, key, high=MAX_JOBS, what="worker processes")


def check_scheduler_address(address: str | None, key: str = "--scheduler") -> None:
    """A Dask scheduler address of the form ``scheme://host:port`` or ``host:port`` (port a
    number), checked without connecting; None passes."""
    from urllib.parse import urlsplit

    if address is None:
        return
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        port = parts.port
    except ValueError:
        port = -1
    if parts.scheme not in _SCHEMES or not parts.hostname or port == -1:
        raise InputError(f"not a Dask scheduler address: {address!r} (give tcp://host:port, "
                         f"e.g. tcp://127.0.0.1:8786; schemes: {', '.join(_SCHEMES)})",
                         key=key)


class InlineExecutor:
    """Run each sample in this process, one after the other."""

    name = "inline"
    workers = 1

    def imap_unordered(self, fn: Callable, context, items: Iterable) -> Iterator:
        for item in items:
            yield fn(context, item)

    def close(self) -> None:
        pass


#: prctl option: the signal a process gets when its parent dies (linux/prctl.h)
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent_pid: int) -> None:
    """End this worker when ``parent_pid`` ends (Linux: PR_SET_PDEATHSIG; else a watchdog)."""
    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
            if os.getppid() != parent_pid:  # the parent died before prctl took effect
                os._exit(1)
            return
    import threading

    def _watch() -> None:  # pragma: no cover - non-Linux
        while os.getppid() == parent_pid:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=_watch, name="hilqual-parent-watchdog", daemon=True).start()


def _worker_init(parent_pid: int) -> None:
    """Pool workers leave SIGINT to the parent, which shuts the pool down, end at once on
    SIGTERM (the pool's ``terminate``: a handler inherited from the parent, turning it into a
    KeyboardInterrupt, would leave a worker blocked on a broken pool's queue), and die with
    their parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent(parent_pid)


class LocalPoolExecutor:
    """A local process pool of ``jobs`` workers with a bounded number of tasks in flight."""

    name = "local"

    def __init__(self, jobs: int, window: int | None = None):
        self.workers = jobs
        self.window = window or 4 * jobs
        context = multiprocessing.get_context("fork" if os.name == "posix" else "spawn")
        self.pool = ProcessPoolExecutor(max_workers=jobs, mp_context=context,
                                        initializer=_worker_init, initargs=(os.getpid(),))

    def imap_unordered(self, fn: Callable, context, items: Iterable) -> Iterator:
        items = iter(items)
        running = set()
        try:
            while True:
                while len(running) < self.window:
                    item = next(items, None)
                    if item is None:
                        break
                    running.add(self.pool.submit(fn, context, item))
                if not running:
                    return
                done, running = wait(running, return_when=FIRST_COMPLETED)
                for future in done:
                    yield future.result()
        finally:
            for future in running:
                future.cancel()

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)

    def abort(self) -> None:
        """Stop now (interrupt): cancel queued work and end the workers."""
        processes = list((getattr(self.pool, "_processes", None) or {}).values())
        queue = getattr(self.pool, "_result_queue", None)  # the shutdown lets go of it
        self.pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        for process in processes:  # ended before the caller cleans up what they were writing
            process.join(timeout=5.0)
        # A worker ended while it sent a result leaves part of a message in the results pipe,
        # which the pool's manager thread would wait on for ever (and the interpreter's exit
        # on that thread): with no writer left, it reads the end of the pipe instead.
        if queue is not None and not any(p.is_alive() for p in processes):
            queue._writer.close()


def _probe(address: str, timeout_s: float = 3.0) -> None:
    """Fail fast on a refused or unresolvable ``tcp://host:port`` (Dask would retry 10 s)."""
    from urllib.parse import urlsplit

    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    if parts.scheme not in ("tcp", "") or not parts.hostname:
        return  # tls://, inproc:// ...: left to distributed
    try:
        port = parts.port or 8786
        with socket.create_connection((parts.hostname, port), timeout=timeout_s):
            pass
    except ValueError as exc:
        raise InputError(f"bad Dask scheduler address {address!r}: {exc}",
                         key="--scheduler") from None
    except OSError as exc:
        raise InputError(f"cannot reach the Dask scheduler at {address!r}: "
                         f"{type(exc).__name__}: {exc}", key="--scheduler") from None


class DaskExecutor:
    """Samples as tasks of a Dask ``distributed`` cluster.

    Raises
    ------
    InputError
        When the scheduler cannot be reached (the message names the address).
    """

    name = "dask"

    def __init__(self, address: str, window: int | None = None, timeout_s: float = 10.0):
        try:
            from distributed import Client
        except ImportError:
            raise InputError("Dask is not installed: pip install 'dask[distributed]' "
                             "(or pip install -e '.[dask]')", key="--scheduler") from None
        self.address = address
        _probe(address)
        try:
            self.client = Client(address, timeout=f"{timeout_s}s", set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot reach the Dask scheduler at {address!r}: "
                             f"{type(exc).__name__}: {exc}", key="--scheduler") from None
        self.workers = max(1, sum(self.client.nthreads().values()))
        self.window = window or 4 * self.workers

    def imap_unordered(self, fn: Callable, context, items: Iterable) -> Iterator:
        from distributed import as_completed

        items = iter(items)
        shared = self.client.scatter(context, broadcast=True, hash=False)
        running = as_completed(loop=self.client.loop)
        in_flight = 0
        try:
            for item in items:
                running.add(self.client.submit(fn, shared, item, pure=False))
                in_flight += 1
                if in_flight >= self.window:
                    break
            for future in running:
                result = future.result()
                future.release()
                in_flight -= 1
                item = next(items, None)
                if item is not None:
                    running.add(self.client.submit(fn, shared, item, pure=False))
                    in_flight += 1
                yield result
        finally:
            for future in list(running.futures):
                future.cancel()
            del shared

    def close(self) -> None:
        self.client.close()

    def abort(self) -> None:
        self.client.close()


#: what the items of the run being executed share in this process: fingerprint -> value
_RUN_SHARED: dict = {}


def per_run(fingerprint: str, build: Callable):
    """What the items of one run share in this process (a worker of the pool, or the parent at
    ``--jobs 1``), built by ``build()`` for the run's first item here.  One run at a time per
    process: another fingerprint drops the last run's, so memory stays flat."""
    if fingerprint not in _RUN_SHARED:
        _RUN_SHARED.clear()
        _RUN_SHARED[fingerprint] = build()
    return _RUN_SHARED[fingerprint]


def forget_run(fingerprint: str) -> None:
    """Drop what :func:`per_run` holds for ``fingerprint`` in this process."""
    _RUN_SHARED.pop(fingerprint, None)


def make_executor(jobs: int = 1, scheduler: str | None = None):
    """The executor for ``--jobs`` / ``--scheduler`` (the environment variable if unset)."""
    check_jobs(jobs)
    address = scheduler or os.environ.get(SCHEDULER_ENV) or None
    check_scheduler_address(address, "--scheduler" if scheduler else SCHEDULER_ENV)
    if address:
        return DaskExecutor(address)
    if jobs == 1:
        return InlineExecutor()
    return LocalPoolExecutor(jobs)
