"""A sweep's process keeps the objects it has made out of the cyclic garbage collector.

A sweep's parent process imports and builds a great deal before its first sample (the
catalogue, the rig, the compiled engine: about a million objects) and more while the samples
run (the summary's and the plots' modules, on :class:`hilqual.sweep.runner._ImportAhead`'s
thread).  Each full collection of the oldest generation walks every object made so far,
found almost nothing to free, and cost 0.1-0.5 s apiece: about 0.3 s before the first sample
and one of 0.2-0.5 s while the pool's workers compute.  Frozen (:func:`gc.freeze`), the
objects that exist are left out of those walks; objects made later are collected as always.
Nothing computed changes: only when the garbage of the frozen objects (if any) is freed.
"""

from __future__ import annotations

import gc
from contextlib import contextmanager
from typing import Iterator

__all__ = ["frozen_objects"]

_OPEN: list[bool] = []   # one entry while the outermost frozen_objects block runs


@contextmanager
def frozen_objects() -> Iterator[None]:
    """Freeze this process's objects out of the cyclic collector for the block.

    The outermost block unfreezes them when it ends (they go back to the oldest generation,
    collected as before), also on an error.  Inside it, a nested block freezes the objects
    made since and leaves the unfreezing to the outer one.  When the collector is disabled,
    or something else has frozen objects already, nothing is done: the collector is left as
    its owner set it.
    """
    if _OPEN:
        gc.freeze()
        yield
        return
    if not gc.isenabled() or gc.get_freeze_count():
        yield
        return
    _OPEN.append(True)
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
        _OPEN.clear()
