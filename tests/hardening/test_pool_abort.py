"""An aborted local pool ends its manager thread even when a worker was stopped mid-send.

A worker terminated while it writes its result leaves part of a message in the results pipe;
the pool's manager thread, reading it, would wait for the rest for ever, and the interpreter's
exit waits on that thread (a ``run-suite`` interrupted at such a moment never exits).
"""

import os
import struct
import sys
import threading
import time

from hilqual.executors import LocalPoolExecutor


def _half_a_result(_context, _item):
    """In the worker: write the first bytes of a result message, then hang (as a worker
    stopped in the middle of sending)."""
    frame = sys._getframe()
    while frame is not None and "result_queue" not in frame.f_locals:
        frame = frame.f_back
    writer = frame.f_locals["result_queue"]._writer
    os.write(writer.fileno(), struct.pack("!i", 1 << 20) + b"part of a result")
    time.sleep(600)


def test_abort_ends_the_manager_thread_reading_a_partial_result():
    executor = LocalPoolExecutor(1)
    results = executor.imap_unordered(_half_a_result, None, [0])
    def wait_for_it():
        try:
            next(results, None)
        except BaseException:  # noqa: BLE001 - the aborted pool's answer: not this test's
            pass

    threading.Thread(target=wait_for_it, daemon=True).start()
    time.sleep(1.0)  # the worker has written its half message
    manager = executor.pool._executor_manager_thread
    assert manager is not None and manager.is_alive()
    executor.abort()
    manager.join(timeout=20)
    assert not manager.is_alive()
