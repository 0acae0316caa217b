"""Trace files: a run's traces written and read back, as Parquet (the default) or CSV.

**Parquet** (Apache Arrow's columnar file format, written and read with pyarrow):

- one column per signal, ``time_s`` first; float64, so a value read back is the value written,
  bit for bit -- or float32 for the columns the writer names (the approved traces keep float32
  where its resolution is far below what their comparison can see, :mod:`hilqual.baselines`);
  the reader returns float64 either way;
- zstd compression of byte-stream-split columns (the bytes of the floats grouped by
  significance, which compresses a noisy float column far better than the floats as they are);
- the file's key-value metadata ``hilqual``: a JSON object ``{"schema": 1, "units": {column:
  SI unit}, "identity": {...}}`` -- the unit of each column (its name's suffix,
  :func:`hilqual.columns.column_unit`; ``""`` for a name without one) and the run's identity
  as the writer gives it (run id, experiment, sweep point, seed, rig, hilqual version).

**CSV**: a header row with the column names, then one row per sample at 7 significant digits
with NaN written ``nan``: the bytes of ``numpy.savetxt(..., fmt="%.7g", delimiter=",")``,
formatted by compiled code (:func:`hilqual.csvformat.csv_bytes`).  No metadata.

Every file is written through :func:`hilqual.fileio.atomic_file`: a kill or a full disk leaves
the old file or none, never a truncated trace, and a symlink at the path is replaced.  Every
read problem is a :class:`~hilqual.errors.TraceError` naming the file.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np
import pandas as pd

from hilqual.columns import TIME_COLUMN, column_unit
from hilqual.errors import TraceError
from hilqual.fileio import atomic_file

__all__ = ["TRACE_FORMATS", "DEFAULT_TRACE_FORMAT", "TRACE_SUFFIXES", "METADATA_KEY",
           "trace_suffix", "write_trace_file", "read_trace_file", "trace_file_columns",
           "trace_file_metadata", "column_units"]

#: the formats a run writes its traces in (``--trace-format``)
TRACE_FORMATS = ("parquet", "csv")
DEFAULT_TRACE_FORMAT = "parquet"
#: the suffixes of trace files this module reads and writes
TRACE_SUFFIXES = (".parquet", ".csv")
#: the key of hilqual's document in a Parquet file's key-value metadata
METADATA_KEY = "hilqual"
METADATA_SCHEMA = 1
#: zstd level of a run's traces: the smaller levels write as fast, the larger ones gain
#: a few per cent of size for several times the time
RUN_LEVEL = 3


def trace_suffix(trace_format: str) -> str:
    """``".parquet"`` or ``".csv"`` for a ``--trace-format`` value (ValueError otherwise)."""
    if trace_format not in TRACE_FORMATS:
        raise ValueError(f"trace format {trace_format!r}: use {' or '.join(TRACE_FORMATS)}")
    return f".{trace_format}"


def column_units(columns: Iterable[str]) -> dict[str, str]:
    """The SI unit of each column by its name's suffix (``""`` for a name without one)."""
    units = {}
    for name in columns:
        try:
            units[str(name)] = column_unit(str(name))
        except ValueError:
            units[str(name)] = ""
    return units


def write_trace_file(trace: pd.DataFrame, path: str | Path, *,
                     identity: Mapping | None = None, float32: Iterable[str] = (),
                     level: int = RUN_LEVEL, no_links: bool = False) -> Path:
    """Write ``trace`` (numeric columns, ``time_s`` first) to ``path``: Parquet or CSV by the
    path's suffix (see the module docstring).

    ``identity`` (JSON-safe values) and ``float32`` (column names) apply to Parquet only;
    ``level`` is the zstd level; ``no_links``: as :func:`hilqual.fileio.atomic_file`.
    Raises ValueError for another suffix.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        from hilqual.csvformat import csv_bytes

        data = csv_bytes(trace.to_numpy(dtype=float), ",".join(map(str, trace.columns)))
    elif suffix == ".parquet":
        data = _parquet_bytes(trace, dict(identity or {}), set(float32), level)
    else:
        raise ValueError(f"a trace file is .parquet or .csv, not {path.name!r}")
    with atomic_file(path, "wb", no_links=no_links) as handle:
        handle.write(data)
    return path


def _parquet_bytes(trace: pd.DataFrame, identity: dict, float32: set, level: int) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    names = [str(c) for c in trace.columns]
    arrays = [pa.array(trace[c].to_numpy(dtype=np.float32 if c in float32 else np.float64))
              for c in trace.columns]
    document = {"schema": METADATA_SCHEMA, "units": column_units(names), "identity": identity}
    schema = pa.schema([pa.field(n, a.type) for n, a in zip(names, arrays)],
                       metadata={METADATA_KEY: json.dumps(document, sort_keys=True,
                                                          ensure_ascii=False, default=str)})
    sink = pa.BufferOutputStream()
    pq.write_table(pa.Table.from_arrays(arrays, schema=schema), sink, compression="zstd",
                   compression_level=level, use_dictionary=False, use_byte_stream_split=True)
    return sink.getvalue().to_pybytes()


def _problem(path: Path, exc: Exception) -> TraceError:
    return TraceError(f"cannot be read as a trace ({type(exc).__name__}: {exc})", file=str(path))


def _parquet_file(path: Path):
    import pyarrow.parquet as pq

    if not path.is_file():
        raise TraceError("no such file" if not path.exists() else "not a regular file",
                         file=str(path))
    try:
        return pq.ParquetFile(path)
    except Exception as exc:  # noqa: BLE001 - pyarrow raises several kinds for a bad file
        raise _problem(path, exc) from None


def trace_file_columns(path: str | Path) -> list[str]:
    """The column names of a trace file, without reading its values."""
    path = Path(path)
    if path.suffix.lower() == ".parquet":
        return list(_parquet_file(path).schema_arrow.names)
    try:
        return [str(c).strip() for c in pd.read_csv(path, nrows=0).columns]
    except FileNotFoundError:
        raise TraceError("no such file", file=str(path)) from None
    except (OSError, ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise _problem(path, exc) from None


def trace_file_metadata(path: str | Path) -> dict:
    """hilqual's metadata of a Parquet trace (``units``, ``identity``); ``{}`` for a CSV file
    or a Parquet file written by another tool."""
    path = Path(path)
    if path.suffix.lower() != ".parquet":
        return {}
    raw = (_parquet_file(path).schema_arrow.metadata or {}).get(METADATA_KEY.encode())
    if raw is None:
        return {}
    try:
        document = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise TraceError(f"its '{METADATA_KEY}' metadata is not JSON ({exc})",
                         file=str(path)) from None
    return document if isinstance(document, dict) else {}


def read_trace_file(path: str | Path, columns: Iterable[str] | None = None) -> pd.DataFrame:
    """A trace file's columns (all, or those of ``columns`` it has, ``time_s`` always) as
    float64, in the file's order.

    Raises
    ------
    TraceError
        Missing or unreadable file, a suffix other than .parquet or .csv.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in TRACE_SUFFIXES:
        raise TraceError(f"unsupported trace type '{path.suffix}': use .parquet or .csv",
                         file=str(path))
    names = trace_file_columns(path)
    wanted = None if columns is None else set(columns) | {TIME_COLUMN}
    use = [c for c in names if wanted is None or c in wanted]
    try:
        if suffix == ".parquet":
            table = _parquet_file(path).read(columns=use)
            frame = pd.DataFrame({n: table.column(n).to_numpy().astype(np.float64, copy=False)
                                  for n in table.column_names})
        else:
            frame = pd.read_csv(path, usecols=use, engine="c")
            frame.columns = [str(c).strip() for c in frame.columns]
    except TraceError:
        raise
    except Exception as exc:  # noqa: BLE001 - pyarrow and pandas raise several kinds
        raise _problem(path, exc) from None
    return frame
