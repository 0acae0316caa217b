"""SIGINT and SIGTERM around the parts of a run that must not stop half-way.

A run turns SIGTERM into :class:`KeyboardInterrupt` (:func:`terminate_as_interrupt`), so Ctrl-C
and ``kill`` stop it the same way.  While the run is recorded (the history transaction,
results.json, junit.xml) :func:`deferred_signals` replaces both handlers with one that only
notes the signal; when the block ends the old handlers are back and a noted signal is raised
then, so the interruption happens after the record is whole.

Blocking the signals with ``pthread_sigmask`` in the main thread is not enough: the kernel
then delivers them to another thread (OpenBLAS's, numba's), Python's C-level handler runs
there and the main thread raises KeyboardInterrupt at its next bytecode, in the middle of the
insert.  Python-level handlers always run in the main thread, so replacing them is what
defers the signal whichever thread receives it.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Iterator

__all__ = ["deferred_signals", "terminate_as_interrupt", "DEFERRED"]

#: The signals :func:`deferred_signals` holds back.
DEFERRED = (signal.SIGINT, signal.SIGTERM)


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signal.Signals(signum).name}")


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt inside the block (the main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def deferred_signals(notify=None, reraise: bool = True) -> Iterator[list[int]]:
    """Hold SIGINT and SIGTERM back for the block; raise the first one noted after it.

    Yields the list of signals noted so far.  ``notify(signum)`` is called when one arrives
    (to say the run will stop once it is recorded).  ``reraise=False``: the caller looks at
    the list after the block and stops itself.  Outside the main thread (where signal
    handlers cannot be set) the block runs unprotected.

    Raises
    ------
    KeyboardInterrupt
        After the block (``reraise``), when SIGINT or SIGTERM arrived during it (the handler in force
        before the block decides: Python's default SIGINT handler and
        :func:`terminate_as_interrupt` both raise KeyboardInterrupt; an ignored signal stays
        ignored).
    """
    noted: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield noted
        return

    def _note(signum, frame):
        noted.append(signum)
        if notify is not None:
            notify(signum)

    previous = {s: signal.signal(s, _note) for s in DEFERRED}
    try:
        yield noted
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if noted and reraise:
        handler = previous[noted[0]]
        if callable(handler):
            handler(noted[0], None)
        elif handler == signal.SIG_DFL:
            raise KeyboardInterrupt(f"signal {signal.Signals(noted[0]).name}")
