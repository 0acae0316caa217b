"""Upper bounds of the counts and seeds a user gives, each with its reason.

A count beyond its bound is an input error (exit 2) whose message states the bound, found
before anything runs: a billion seeds or samples would otherwise plan for hours or exhaust
memory before saying anything.  No imports beyond :mod:`hilqual.errors`: the command line
checks its options with them before loading anything heavy.
"""

from __future__ import annotations

from hilqual.errors import InputError

__all__ = ["MAX_SEED", "MAX_SEEDS", "MAX_JOBS", "MAX_LINEAR_SAMPLES", "MAX_SWEEP_SAMPLES",
           "check_count", "check_seed"]

#: the largest seed (an experiment's ``seed``, ``--seed``): a 32-bit word, as numpy's
#: generators take a seed; an experiment's seed plus ``--seed`` stays far inside the
#: history's 64-bit integers
MAX_SEED = 2 ** 32 - 1
#: seeds of one run (``--seeds N``): each multiplies the run's tasks; 1000 runs of the
#: bundled catalogue are days of CPU
MAX_SEEDS = 1000
#: local worker processes (``--jobs``): more than the cores of any machine a run is meant
#: for; each worker holds a compiled engine (~200 MB)
MAX_JOBS = 256
#: instants of ``linearize --samples``: each is one linearisation of the compiled step
#: (about a second); a window of 1000 is already a quarter of an hour
MAX_LINEAR_SAMPLES = 1000
#: Monte Carlo samples per grid point of a sweep (``samples``, ``--samples``): the sample
#: store and the summary hold every one
MAX_SWEEP_SAMPLES = 1_000_000


def check_count(value: int, key: str, *, high: int, what: str, low: int = 1,
                file: str | None = None) -> int:
    """``value`` when ``low <= value <= high``, else an InputError naming ``key`` and the bound."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(f"{key} takes a whole number of {what}, got {value!r}", file=file,
                         key=key)
    if value < low:
        raise InputError(f"{key} must be at least {low}, got {value}", file=file, key=key)
    if value > high:
        raise InputError(f"{key} takes at most {high} {what}, got {value}", file=file, key=key)
    return value


def check_seed(value: int, key: str, file: str | None = None) -> int:
    """A seed: a non-negative integer of at most :data:`MAX_SEED`."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise InputError(f"{key} must be a non-negative integer, got {value!r}", file=file,
                         key=key)
    if value > MAX_SEED:
        raise InputError(f"{key} is at most {MAX_SEED} (a 32-bit seed), got {value}",
                         file=file, key=key)
    return value
