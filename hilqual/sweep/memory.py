"""A sweep's processes keep the memory they free for their next sample.

Every sample allocates the same large arrays again: the step inputs, the sensor noise, the
trace and its DataFrame (a few MB each for a 10 s record at 1 kHz).  glibc's malloc serves a
block above its mmap threshold with fresh pages from the kernel and gives them back when it
is freed, so each sample pays the kernel for zeroed pages and for unmapping them again (about
1.5 s of system time per 200 C3 samples, a tenth of the samples' CPU).  With the mmap
threshold and the trim threshold raised, such blocks stay in the heap and the next sample
reuses them.  What is computed does not change: where a block lives changes no number.  The
memory kept is at most what the process once used (a sample's peak), not growing with the
number of samples.

Elsewhere than glibc (macOS, musl) :func:`keep_freed_memory` does nothing.
"""

from __future__ import annotations

import sys

__all__ = ["keep_freed_memory", "MMAP_THRESHOLD_BYTES", "TRIM_THRESHOLD_BYTES"]

#: blocks below this come from the heap, not from their own pages [B] (glibc's largest
#: allowed value on 64-bit systems: 32 MiB)
MMAP_THRESHOLD_BYTES = 32 * 1024 * 1024
#: free memory at the top of the heap kept rather than given back [B]
TRIM_THRESHOLD_BYTES = 256 * 1024 * 1024

#: mallopt parameters (glibc malloc.h)
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3

_DONE: list[bool] = []


def keep_freed_memory() -> bool:
    """Set this process's malloc to keep freed large blocks (once; later calls do nothing).

    Returns True when glibc took both settings (also on a later call), else False.
    """
    if _DONE:
        return _DONE[0]
    ok = False
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None)
            mallopt = libc.mallopt
            mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
            ok = (mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES) == 1
                  and mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES) == 1)
        except (OSError, AttributeError):  # no glibc: the defaults stay
            ok = False
    _DONE.append(ok)
    return ok
