"""The columns of one trace as the metrics and H1 read them: contiguous read-only arrays, each
read from the frame once.

The twin's trace frame holds its columns as strides through the rows its loop wrote (a
column of a 14 s record is 14,000 values 256 bytes apart), and every pass over such a column
(a window mask, an absolute value, a comparison with a limit) runs through one cache line
per sample.  A column copied once into one contiguous array makes the passes after the copy
cheap (H1's saturation check makes eight over the time column: 330 -> 40 us on C3's 14 s
record); for a column read once the copy costs about what it saves.  The values are the same.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["TraceArrays"]


class TraceArrays:
    """``trace``'s columns by name, each a contiguous read-only array read from the frame at
    its first use (:func:`hilqual.qualify.measure.measure` and
    :func:`hilqual.qualify.health.experiment_health` of one run share one).

    ``name in arrays`` says whether the trace has the column; :attr:`names` are its columns.
    """

    def __init__(self, trace: pd.DataFrame):
        self.trace = trace
        self.names = frozenset(trace.columns)
        self._arrays: dict[str, np.ndarray] = {}

    def __contains__(self, name: object) -> bool:
        return name in self.names

    def __getitem__(self, name: str) -> np.ndarray:
        found = self._arrays.get(name)
        if found is None:
            values = self.trace[name].to_numpy()
            found = np.ascontiguousarray(values)
            if found is not values:
                found.flags.writeable = False  # shared by every reader, as the frame's own
            self._arrays[name] = found
        return found
