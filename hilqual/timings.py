"""How long a slow stage took the last time on this machine: the estimates the commands print.

The engine's compilation and a rig's calibration, and the rendering of the reports, take from
about a second to over a minute depending on the machine, its load and what is cached.  So
the command line says what it measured here before -- "last time here: 37 s" -- instead of a
fixed guess.  Each stage's last wall time is kept under a key naming the stage and what it
worked on (``report:34`` -- the reports of 34 experiments; a tiny run says nothing of a big
one) in ``timings.json`` of hilqual's cache folder (``$HILQUAL_CACHE_DIR`` or
``~/.cache/hilqual``); nothing else reads it, and a missing or unreadable file only means no
estimate.
"""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["last_seconds", "record", "estimate"]

_FILE = "timings.json"


def _path() -> Path:
    from hilqual._jit_cache import cache_root

    return cache_root() / _FILE


def _read() -> dict:
    try:
        data = json.loads(_path().read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def last_seconds(stage: str) -> float | None:
    """The stage's last wall time here [s], or None when it has not been timed here."""
    entry = _read().get(stage)
    try:
        return float(entry["seconds"])
    except (TypeError, KeyError, ValueError):
        return None


def record(stage: str, seconds: float) -> None:
    """Keep ``seconds`` as the stage's last wall time."""
    from hilqual.fileio import write_atomic

    data = _read()
    data[stage] = {"seconds": round(float(seconds), 2)}
    try:
        write_atomic(_path(), json.dumps(data, indent=1, sort_keys=True))
    except OSError:  # a read-only cache folder: no estimate next time, nothing else
        pass


def estimate(stage: str, unknown: str = "not timed here before") -> str:
    """``"last time here: 37 s"``, or ``unknown``."""
    seconds = last_seconds(stage)
    if seconds is None:
        return unknown
    return f"last time here: {seconds:.0f} s" if seconds >= 10 else \
        f"last time here: {seconds:.1f} s"
