"""Input checks shared by the metric functions.

Metric functions take raw arrays; these helpers turn them into 1-D float
arrays and raise :class:`~hilqual.errors.TraceError` naming the column when
the data cannot be used.  The names default to the trace column names of
docs/CONTRACTS.md (``time_s``) or to the argument name.

Sampling rules (documented once, used everywhere):

- time must be finite and *strictly* increasing: a repeated or decreasing
  time stamp is an error, never silently sorted;
- step, oscillation, noise and tracking metrics work on non-uniform sampling
  directly (crossings are interpolated linearly between the two samples that
  bracket them);
- spectral metrics need uniform sampling: a record whose sample period varies
  by more than :data:`UNIFORM_RTOL` is linearly resampled onto a uniform grid
  at its median sample period (:func:`uniform`).

A read-only array that owns its values (the trace columns of
:class:`hilqual.qualify.arrays.TraceArrays`, read by every metric of a run) is checked
once: the checks it passed are kept by its identity for as long as it lives.
"""

from __future__ import annotations

import weakref

import numpy as np

from hilqual.errors import TraceError

__all__ = [
    "UNIFORM_RTOL",
    "as_time",
    "as_signal",
    "is_uniform",
    "sample_period",
    "uniform",
    "window_mask",
]

#: relative spread of the sample period [1] below which a record counts as uniform
UNIFORM_RTOL = 1e-6


def as_time(t, name: str = "time_s", min_samples: int = 2) -> np.ndarray:
    """Check a time vector and return it as a 1-D float array.

    Parameters
    ----------
    t : array_like
        Time stamps [s].
    name : str, default "time_s"
        Column name used in error messages.
    min_samples : int, default 2
        Fewest samples accepted.

    Raises
    ------
    TraceError
        Not 1-D, too short, not finite, repeated or decreasing time.
    """
    t = _as_1d(t, name)
    if t.size < min_samples:
        raise TraceError(f"needs at least {min_samples} samples, got {t.size}", key=name)
    if _passed(t, "time"):
        return t
    _check_finite(t, name)
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        what = "repeated" if dt[k - 1] == 0 else "decreasing (not monotonic)"
        raise TraceError(
            f"time is {what} at sample {k}: {t[k - 1]!r} s then {t[k]!r} s; "
            "time must be strictly increasing",
            key=name,
        )
    _pass(t, "finite", "time")
    return t


def as_signal(y, t: np.ndarray, name: str) -> np.ndarray:
    """Check a signal sampled at ``t`` and return it as a 1-D float array.

    Raises
    ------
    TraceError
        Not 1-D, a length different from ``t``, or a NaN / infinite value.
    """
    y = _as_1d(y, name)
    if y.size != t.size:
        raise TraceError(f"has {y.size} samples but time has {t.size}", key=name)
    if not _passed(y, "finite"):
        _check_finite(y, name)
        _pass(y, "finite")
    return y


#: the checks passed by read-only arrays that own their values: id -> (reference, checks)
_PASSED: dict[int, tuple[weakref.ref, set[str]]] = {}


def _passed(x: np.ndarray, check: str) -> bool:
    """Did this very array pass ``check`` before (and cannot have changed since)?"""
    entry = _PASSED.get(id(x))
    return entry is not None and entry[0]() is x and check in entry[1]


def _pass(x: np.ndarray, *checks: str) -> None:
    """Keep that ``x`` passed ``checks`` -- when its values cannot change: read-only and its
    own (a writeable array, or a view of another's values, is checked at every use)."""
    if x.flags.writeable or not x.flags.owndata:
        return
    key = id(x)
    entry = _PASSED.get(key)
    if entry is None or entry[0]() is not x:
        # forgotten when the array goes (before its id can name another)
        entry = _PASSED[key] = (weakref.ref(x, lambda _, key=key: _PASSED.pop(key, None)),
                                set())
    entry[1].update(checks)


def sample_period(t: np.ndarray) -> float:
    """Median sample period [s] of a strictly increasing time vector."""
    return float(np.median(np.diff(t)))


def is_uniform(t: np.ndarray, rtol: float = UNIFORM_RTOL) -> bool:
    """True when every sample period is within ``rtol`` of the median one."""
    dt = np.diff(t)
    med = np.median(dt)
    return bool(np.all(np.abs(dt - med) <= rtol * med))


def uniform(t: np.ndarray, *signals: np.ndarray) -> tuple[np.ndarray, ...]:
    """Return ``(t, *signals)`` on a uniform grid at the median sample period.

    A uniform record is returned unchanged; otherwise every signal is linearly
    interpolated onto ``t[0] + k * median(diff(t))``.
    """
    if is_uniform(t):
        return (t, *signals)
    dt = sample_period(t)
    n = int(np.floor((t[-1] - t[0]) / dt + 1e-9)) + 1
    grid = t[0] + dt * np.arange(n)
    return (grid, *(np.interp(grid, t, s) for s in signals))


def window_mask(t: np.ndarray, window, name: str = "window") -> np.ndarray:
    """Boolean mask of the samples with ``window[0] <= t <= window[1]``.

    ``window`` is ``(start_s, end_s)``; either end may be None (open).  None
    selects every sample.

    Raises
    ------
    TraceError
        Fewer than two samples fall in the window.
    """
    if window is None:
        return np.ones(t.size, dtype=bool)
    start, end = window
    mask = np.ones(t.size, dtype=bool)
    if start is not None:
        mask &= t >= start
    if end is not None:
        mask &= t <= end
    if np.count_nonzero(mask) < 2:
        raise TraceError(
            f"window {window} s holds fewer than 2 samples of the record "
            f"[{t[0]:g}, {t[-1]:g}] s",
            key=name,
        )
    return mask


def _as_1d(x, name: str) -> np.ndarray:
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TraceError(f"is not numeric ({exc})", key=name) from None
    arr = np.squeeze(arr) if arr.ndim > 1 else arr
    if arr.ndim != 1:
        raise TraceError(f"must be one-dimensional, got shape {np.shape(x)}", key=name)
    return arr


def _check_finite(x: np.ndarray, name: str) -> None:
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        k = int(bad[0])
        raise TraceError(
            f"has {bad.size} non-finite value(s) (NaN or inf), first at sample {k}", key=name
        )
