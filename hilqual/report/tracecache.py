"""Trace columns a report read before, kept as arrays: a re-render parses no CSV again.

Parsing a full run's traces (58 CSV files, the dozen columns the plots use) is most of what
reading a run folder costs.  The parsed columns of a trace are kept in
``$HILQUAL_CACHE_DIR/report-traces`` (``~/.cache/hilqual`` by default) as an uncompressed
``.npz``, by a key of what a bytecode cache keys by -- the file's resolved path, size,
modification time [ns] and inode -- with the column names asked for and the pandas version:
a trace written again has another key.  The files go through
:class:`~hilqual.report.plotcache.PlotCache` (a digest heading each file, written to a
temporary name and renamed, the least recently used pruned), so a torn or foreign file is
parsed again.  The frame read back equals the parsed one (same columns in the same order,
same dtypes, same values, a default index); a column that is not numeric is never kept.
"""

from __future__ import annotations

import hashlib
import io
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from hilqual._jit_cache import cache_root
from hilqual.report.plotcache import PlotCache

__all__ = ["cached_columns", "TraceCache"]

#: the cache folder is pruned to three quarters of this [bytes] when it grows past it
MAX_BYTES = 1024 * 1024 * 1024
_KIND = "npz"
_FORMAT = "1"


class TraceCache(PlotCache):
    """Parsed trace columns by key in ``folder`` (default: the cache root's
    ``report-traces``)."""

    def __init__(self, folder: str | Path | None = None):
        super().__init__(folder if folder is not None else cache_root() / "report-traces")

    def prune(self, max_bytes: int = MAX_BYTES) -> None:
        super().prune(max_bytes)


def _key(path: Path, wanted) -> str | None:
    try:
        resolved = path.resolve()
        stat = resolved.stat()
    except OSError:
        return None
    text = (f"{_FORMAT}|{resolved}|{stat.st_size}|{stat.st_mtime_ns}|{stat.st_ino}|"
            f"{sorted(map(str, wanted))!r}|{pd.__version__}|{np.__version__}")
    return hashlib.blake2b(text.encode(), digest_size=20).hexdigest()


def _pack(frame: pd.DataFrame) -> bytes | None:
    if not isinstance(frame.index, pd.RangeIndex) or frame.index.start != 0 \
            or frame.index.step != 1 or frame.columns.has_duplicates:
        return None
    arrays = {}
    for n, column in enumerate(frame.columns):
        values = frame[column].to_numpy()
        if values.dtype.kind not in "biuf":
            return None
        arrays[f"c{n}"] = values
    buf = io.BytesIO()
    np.savez(buf, names=np.array([str(c) for c in frame.columns], dtype=str), **arrays)
    return buf.getvalue()


def _unpack(payload: bytes) -> pd.DataFrame | None:
    try:
        with np.load(io.BytesIO(payload), allow_pickle=False) as data:
            names = [str(name) for name in data["names"]]
            return pd.DataFrame({name: data[f"c{n}"] for n, name in enumerate(names)})
    except (OSError, ValueError, KeyError):
        return None


def cached_columns(path: Path, wanted, parse: Callable[[], pd.DataFrame],
                   cache: TraceCache | None = None) -> pd.DataFrame:
    """The frame ``parse()`` gives for the trace ``path`` and the column names ``wanted``,
    read back from the cache when this file was parsed before (see the module docstring)."""
    cache = cache or TraceCache()
    key = _key(Path(path), wanted)
    if key is not None:
        payload = cache.get(key, _KIND)
        frame = _unpack(payload) if payload is not None else None
        if frame is not None:
            return frame
    frame = parse()
    payload = _pack(frame) if key is not None else None
    if payload is not None:
        cache.put(key, _KIND, payload)
        cache.prune()
    return frame
