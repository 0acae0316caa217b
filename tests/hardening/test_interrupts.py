"""hilqual.interrupts: SIGINT/SIGTERM held back during the record, raised after it -- whichever
thread the kernel delivers them to."""

import os
import signal
import sqlite3
import threading

import pytest

from hilqual.interrupts import deferred_signals, terminate_as_interrupt


def _signal_from_another_thread(signum):
    """Deliver ``signum`` to a thread that is not the main one (as the kernel does when the
    main thread blocks it: OpenBLAS's and numba's threads receive it)."""
    def deliver():
        signal.pthread_kill(threading.get_ident(), signum)

    thread = threading.Thread(target=deliver)
    thread.start()
    thread.join()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_the_block_is_raised_after_it(signum, tmp_path):
    db = sqlite3.connect(tmp_path / "h.sqlite")
    db.execute("CREATE TABLE runs (id INTEGER)")
    with terminate_as_interrupt():
        with pytest.raises(KeyboardInterrupt):
            with deferred_signals() as noted:
                with db:  # the transaction the signal must not cut
                    db.execute("INSERT INTO runs VALUES (1)")
                    _signal_from_another_thread(signum)
                    for _ in range(1000):  # bytecodes on which a KeyboardInterrupt would fire
                        pass
                    db.execute("INSERT INTO runs VALUES (2)")
                assert noted == [signum]
    assert db.execute("SELECT count(*) FROM runs").fetchone()[0] == 2


def test_without_a_signal_nothing_is_raised_and_the_handlers_are_back():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with deferred_signals() as noted:
        pass
    assert noted == []
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_reraise_false_leaves_the_stop_to_the_caller():
    seen = []
    with deferred_signals(notify=seen.append, reraise=False) as noted:
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):
            pass
    assert noted == [signal.SIGINT] and seen == [signal.SIGINT]


def test_terminate_as_interrupt_turns_sigterm_into_keyboardinterrupt():
    with pytest.raises(KeyboardInterrupt):
        with terminate_as_interrupt():
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(100000):
                pass
