"""Names of the trace contract (docs/CONTRACTS.md) that light modules need without loading
pandas or the rig: the command line's defaults, the report's reader."""

from __future__ import annotations

__all__ = ["TIME_COLUMN"]

#: the time column of every trace [s], first in the table
TIME_COLUMN = "time_s"
