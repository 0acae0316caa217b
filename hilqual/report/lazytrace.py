"""A trace of the report read only when a plot is drawn from it.

A re-render whose plots all come from the plot cache (:mod:`hilqual.report.plotcache`)
draws nothing, so it needs of a trace only what the page says of it: which columns it has,
which of them hold finite values and which vary (the panels of its time-trace plot, hence the
plot's height), and what stands for its data in the plot's fingerprint.  A :class:`Trace`
is known by the SHA-256 of what its file holds (:func:`content_digest`: a Parquet file's column
chunks and its units, not the run's identity it carries, so the same data written by the next
run is the same trace; a full run's 74 MB hash in about 0.05 s, where reading and hashing
their columns took ten times that): the fingerprint of a plot holding a Trace
feeds that digest with the column names asked for, and the :class:`TraceShape` of those
columns is kept in the plot cache's folder by the same digest, the package source and the
versions of the libraries that read the file.  The columns themselves
(:func:`hilqual.report.run.read_trace_columns`) are read at the first use of
:attr:`Trace.frame`, and only while the file still holds what its digest was taken of; a file
whose shape is not remembered is read at once, so a trace that cannot be read is reported as
before.
"""

from __future__ import annotations

import functools
import hashlib
import json
import re
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hilqual.errors import HilqualError, TraceError
from hilqual.report.plotcache import PlotCache, source_digest
from hilqual.report.run import read_trace_columns

if TYPE_CHECKING:   # pandas is imported where a trace is read
    import pandas as pd

__all__ = ["Trace", "TraceShape", "shape_of", "frame_of", "read_traces", "content_digest"]

_KIND = "shape"
_PARQUET_MAGIC = b"PAR1"
#: the start of the hilqual document in a Parquet footer (written with sorted keys)
_DOCUMENT = re.compile(rb'\{"identity": ')


def content_digest(path: Path, data: bytes) -> str:
    """SHA-256 [hex] of the trace file ``path`` whose bytes are ``data``, as far as a plot
    of it can tell: for a Parquet file hilqual wrote, its column chunks (everything between
    the leading magic and the footer: the values, their page headers and statistics) and
    its hilqual document without ``identity`` (the run id and rig path the writer stamps on
    each trace; the units name the columns); for any other file, its bytes."""
    found = _parquet_parts(data) if path.suffix.lower() == ".parquet" else None
    if found is None:
        return hashlib.sha256(data).hexdigest()
    chunks, document = found
    document.pop("identity", None)
    digest = hashlib.sha256(b"parquet column chunks\0")
    digest.update(chunks)
    digest.update(json.dumps(document, sort_keys=True, ensure_ascii=True).encode())
    return digest.hexdigest()


def _parquet_parts(data: bytes):
    """(column chunks, hilqual document) of a Parquet file's bytes, or None."""
    if len(data) < 12 or data[:4] != _PARQUET_MAGIC or data[-4:] != _PARQUET_MAGIC:
        return None
    start = len(data) - 8 - struct.unpack("<I", data[-8:-4])[0]
    if start < 4:
        return None
    footer = data[start:-8].decode("latin-1")
    found = _DOCUMENT.search(data, start, len(data) - 8)
    if found is None:
        return None
    try:
        document, _ = json.JSONDecoder().raw_decode(footer, found.start() - start)
    except ValueError:
        return None
    return (memoryview(data)[4:start], document) if isinstance(document, dict) else None


@dataclass(frozen=True)
class TraceShape:
    """What a time-trace plot's layout needs of a trace: its columns in order, the number of
    rows, the columns with a finite value and those whose finite values are not all equal."""

    columns: tuple[str, ...]
    rows: int
    with_data: frozenset
    varying: frozenset

    @classmethod
    def of(cls, frame: pd.DataFrame) -> TraceShape:
        with_data, varying = set(), set()
        for column in frame.columns:
            try:
                values = frame[column].to_numpy(float)
            except (TypeError, ValueError):
                continue
            if np.isfinite(values).any():
                with_data.add(str(column))
                if np.nanmax(values) > np.nanmin(values):
                    varying.add(str(column))
        return cls(tuple(map(str, frame.columns)), len(frame), frozenset(with_data),
                   frozenset(varying))

    def to_json(self) -> bytes:
        return json.dumps({"columns": list(self.columns), "rows": self.rows,
                           "with_data": sorted(self.with_data),
                           "varying": sorted(self.varying)}).encode()

    @classmethod
    def from_json(cls, payload: bytes) -> TraceShape | None:
        try:
            data = json.loads(payload)
            return cls(tuple(map(str, data["columns"])), int(data["rows"]),
                       frozenset(map(str, data["with_data"])),
                       frozenset(map(str, data["varying"])))
        except (ValueError, KeyError, TypeError):
            return None


@functools.lru_cache(maxsize=None)
def _readers() -> str:
    """The versions of the libraries a trace is read with (pandas and pyarrow as installed,
    without importing them)."""
    from importlib import metadata

    found = []
    for name in ("pandas", "pyarrow"):
        try:
            found.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            found.append(f"{name} none")
    return "|".join([*found, f"numpy {np.__version__}"])


class Trace:
    """The columns ``wanted`` of the trace file ``path``, read at the first use of
    :attr:`frame`.  Raises what :func:`~hilqual.report.run.read_trace_columns` raises
    (a :class:`~hilqual.errors.TraceError`) when the file cannot be read."""

    def __init__(self, path: Path, wanted, cache: PlotCache | None = None):
        self.path, self.wanted = Path(path), tuple(sorted(map(str, wanted)))
        self._frame: pd.DataFrame | None = None
        self.digest: str | None = None
        try:
            data = self.path.read_bytes()
        except OSError:
            data = None
        if data is None:
            self.frame   # noqa: B018 - raises the reader's own error for this file
            data = self.path.read_bytes()
        self.digest = content_digest(self.path, data)
        del data
        self.shape = self._shape(cache if cache is not None else PlotCache())

    @property
    def frame(self) -> pd.DataFrame:
        """The columns read from the file (once); a TraceError when the file no longer holds
        what its digest was taken of (a plot is never drawn, nor kept in the plot cache, from
        other data than its fingerprint names)."""
        if self._frame is None:
            frame = read_trace_columns(self.path, self.wanted)
            if self.digest is not None and _digest(self.path) != self.digest:
                raise TraceError("the trace file changed while the report was being made",
                                 file=str(self.path))
            self._frame = frame
        return self._frame

    def __fingerprint__(self) -> str:
        """What stands for the trace's data in a plot's fingerprint."""
        return f"{self.digest}|{self.wanted!r}|{_readers()}"

    def _shape(self, cache: PlotCache) -> TraceShape:
        digest = hashlib.blake2b(source_digest(), digest_size=20)
        digest.update(self.__fingerprint__().encode())
        key = digest.hexdigest()
        payload = cache.get(key, _KIND)
        shape = TraceShape.from_json(payload) if payload is not None else None
        if shape is None:
            shape = TraceShape.of(self.frame)
            cache.put(key, _KIND, shape.to_json())
        return shape


def _digest(path: Path) -> str | None:
    try:
        return content_digest(path, path.read_bytes())
    except OSError:
        return None


def read_traces(plots) -> None:
    """Read now every Trace the ``plots``' drawings hold (in their closures, also inside
    lists, tuples, dicts and nested functions): before processes are forked to draw them, so
    each trace is read once, here, not in every process that draws from it."""
    seen: set[int] = set()

    def visit(value) -> None:
        if id(value) in seen:
            return
        seen.add(id(value))
        if isinstance(value, Trace):
            value.frame   # noqa: B018 - read and kept
        elif isinstance(value, (list, tuple)):
            for item in value:
                visit(item)
        elif isinstance(value, dict):
            for item in value.values():
                visit(item)
        elif callable(value) and hasattr(value, "__closure__"):
            for cell in value.__closure__ or ():
                visit(cell.cell_contents)

    for plot in plots:
        try:
            visit(plot.draw)
        except HilqualError:   # drawn (and said) where the plot is drawn
            continue


def shape_of(data) -> TraceShape:
    """The :class:`TraceShape` of a Trace or a frame."""
    return data.shape if isinstance(data, Trace) else TraceShape.of(data)


def frame_of(data) -> pd.DataFrame | None:
    """The frame of a Trace (read now, if not yet), a frame, or None."""
    return data.frame if isinstance(data, Trace) else data
