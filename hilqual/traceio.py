"""Read a recorded or reference trace from Parquet, CSV or MATLAB ``.mat`` into a DataFrame.

A trace is a table with a time column (``time_s`` by default, docs/CONTRACTS.md)
and one column per signal.  Accepted files:

- ``.parquet``: one column per signal (as hilqual writes traces, :mod:`hilqual.tracefile`;
  any Parquet file of numeric columns);
- ``.csv``: a header row with the column names (as hilqual writes traces with
  ``--trace-format csv``);
- ``.mat`` (MATLAB v4–v7, :func:`scipy.io.loadmat`), as Simulink and xPC
  Target logs are saved:

  * plain named vectors (``time_s``, ``pressure_a_pa``, …);
  * a struct of vectors (``log.time_s``, ``log.pressure_a_pa``, …): the field
    names become the columns (``struct.field`` when two structs share a name);
  * a Simulink *structure with time* (``out.time``, ``out.signals(i).values``
    with ``label``): the time is ``time`` and each signal its label
    (``signal1``, … when unlabelled);
  * matrices with one column per signal: ``name_1``, ``name_2``, … (MATLAB's
    1-based column numbers).

  Only vectors as long as the time column are kept; scalars, strings and
  vectors of other lengths (parameters) are left out.  MATLAB v7.3 (HDF5)
  files are not read: save with ``-v7``.

The time column must be finite and strictly increasing; the columns asked for
must exist and hold finite numbers no larger than :data:`MAX_MAGNITUDE`.  Other
columns may hold NaN (a reference that does not apply, docs/CONTRACTS.md).  Every error is a
:class:`~hilqual.errors.TraceError` naming the file and the column.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np
import pandas as pd

from hilqual.columns import TIME_COLUMN
from hilqual.errors import TraceError, did_you_mean
from hilqual.metrics._validate import as_time

__all__ = ["read_trace", "check_trace", "TIME_COLUMN"]

#: The largest magnitude a checked column may hold: far beyond any SI signal of a rig
#: (1e9 Pa is 145 000 psi) and small enough that squares and sums stay finite in float64.
MAX_MAGNITUDE = 1e150


def read_trace(path, *, time: str = TIME_COLUMN, columns: Iterable[str] = ()) -> pd.DataFrame:
    """Read a trace file and check its time column and the columns asked for.

    Parameters
    ----------
    path : str or Path
        A ``.parquet``, ``.csv`` or ``.mat`` file.
    time : str, default "time_s"
        Name of the time column [s].
    columns : iterable of str
        Columns that must exist and hold finite numbers.

    Returns
    -------
    pandas.DataFrame
        The time column first, then the other columns.

    Raises
    ------
    TraceError
        Missing or unreadable file, unsupported type, missing column, NaN or bad time.
    """
    path = Path(path)
    if not path.exists():
        raise TraceError("no such file", file=str(path))
    if not path.is_file():  # a FIFO would block the reader, a folder is no trace
        raise TraceError("not a regular file (a folder, a FIFO or a device)", file=str(path))
    suffix = path.suffix.lower()
    if suffix == ".csv":
        frame = _read_csv(path)
    elif suffix == ".parquet":
        from hilqual.tracefile import read_trace_file

        frame = read_trace_file(path)
    elif suffix == ".mat":
        frame = _read_mat(path, time)
    else:
        raise TraceError(f"unsupported trace type '{path.suffix}': use .parquet, .csv or "
                         ".mat", file=str(path))
    return check_trace(frame, time=time, columns=columns, source=str(path))


def check_trace(frame: pd.DataFrame, *, time: str = TIME_COLUMN, columns: Iterable[str] = (),
                source: str | None = None) -> pd.DataFrame:
    """Check a trace table (see :func:`read_trace`) and return it with ``time`` first."""
    names = [time, *[c for c in columns if c != time]]
    for name in names:
        if name not in frame.columns:
            hint = "; choose it with --time COL" if name == time else ""
            guess = did_you_mean(name, frame.columns)
            guess += " " if guess else ""
            raise TraceError(
                f"no column '{name}' in the trace ({guess}columns: {_listing(frame.columns)})"
                f"{hint}", file=source, key=name)
        if not pd.api.types.is_numeric_dtype(frame[name]):
            raise TraceError("is not numeric", file=source, key=name)
    try:
        t = as_time(frame[time].to_numpy(dtype=float), name=time)
    except TraceError as exc:
        raise TraceError(exc.problem, file=source, key=time) from None
    for name in names[1:]:
        values = frame[name].to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise TraceError(
                f"has {bad.size} NaN or infinite value(s), first at t = {t[bad[0]]:g} s "
                f"(row {bad[0]})", file=source, key=name)
        huge = np.flatnonzero(np.abs(values) > MAX_MAGNITUDE)
        if huge.size:
            raise TraceError(
                f"has {huge.size} value(s) beyond ±{MAX_MAGNITUDE:g}, first {values[huge[0]]:g} "
                f"at t = {t[huge[0]]:g} s (row {huge[0]}): no physical signal in SI is that "
                "large, and its squares overflow the metrics", file=source, key=name)
    return frame[[time, *[c for c in frame.columns if c != time]]]


def _listing(columns) -> str:
    names = [str(c) for c in columns]
    return ", ".join(names[:20]) + (", …" if len(names) > 20 else "")


def _read_csv(path: Path) -> pd.DataFrame:
    try:
        frame = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise TraceError(f"cannot be read as CSV ({exc})", file=str(path)) from None
    frame.columns = [str(c).strip() for c in frame.columns]
    return frame


def _read_mat(path: Path, time: str) -> pd.DataFrame:
    if path.stat().st_size == 0:
        raise TraceError("is empty (0 bytes): not a MATLAB file", file=str(path))
    import scipy.io  # here: only a .mat file needs it (a tenth of a second to import)

    try:
        data = scipy.io.loadmat(path, simplify_cells=True)
    except NotImplementedError:
        raise TraceError("MATLAB v7.3 (HDF5) files are not supported: save with -v7",
                         file=str(path)) from None
    except (ValueError, OSError, TypeError, scipy.io.matlab.MatReadError) as exc:
        raise TraceError(f"cannot be read as a MATLAB file ({exc})", file=str(path)) from None
    try:
        vectors = list(_flatten(data))
    except _StructProblem as exc:
        raise TraceError(exc.problem, file=str(path), key=exc.key) from None
    named = _short_names(vectors)
    lengths = {name: v.size for name, v in named.items()}
    if time not in named:
        raise TraceError(f"no variable or field '{time}' (found: {_listing(named)}); "
                         "choose the time with --time COL", file=str(path), key=time)
    n = lengths[time]
    return pd.DataFrame({name: v for name, v in named.items() if v.size == n})


def _flatten(value, path: tuple[str, ...] = ()) -> Iterator[tuple[tuple[str, ...], np.ndarray]]:
    """Yield ``(path, vector)`` for every numeric vector in a loaded ``.mat`` tree."""
    if isinstance(value, dict):
        if "signals" in value and "time" in value:
            yield from _simulink(value, path)
            return
        for key, item in value.items():
            if not key.startswith("__"):
                yield from _flatten(item, (*path, key))
        return
    if isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray)
                                             and value.dtype == object):
        for i, item in enumerate(np.ravel(np.asarray(value, dtype=object))):
            yield from _flatten(item, (*path[:-1], f"{path[-1]}_{i + 1}") if path else (str(i),))
        return
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf" or arr.size < 2:
        return
    if arr.ndim == 1:
        yield path, arr.astype(float)
    elif arr.ndim == 2:
        cols = arr if arr.shape[0] >= arr.shape[1] else arr.T
        for j in range(cols.shape[1]):
            yield (*path[:-1], f"{path[-1]}_{j + 1}"), cols[:, j].astype(float)


class _StructProblem(ValueError):
    """A ``.mat`` structure without the fields its form needs (key: the MATLAB path)."""

    def __init__(self, problem: str, key: str):
        super().__init__(problem)
        self.problem, self.key = problem, key


def _simulink(value: dict, path: tuple[str, ...]):
    """A Simulink structure with time: ``time`` and ``signals(i).values`` / ``label``."""
    where = ".".join(path) or "struct"
    try:
        yield (*path, "time"), np.asarray(value["time"], dtype=float).ravel()
    except (TypeError, ValueError):
        raise _StructProblem("the Simulink time is not numeric", f"{where}.time") from None
    signals = value["signals"]
    if isinstance(signals, dict):
        signals = [signals]
    signals = list(np.ravel(np.asarray(signals, dtype=object)))
    for i, sig in enumerate(signals):
        key = f"{where}.signals({i + 1})"
        if not isinstance(sig, dict) or "values" not in sig:
            raise _StructProblem("a Simulink 'structure with time' signal without 'values' "
                                 "(save the log as Structure With Time or as plain vectors)",
                                 f"{key}.values")
        label = _text(sig.get("label")) or f"signal{i + 1}"
        try:
            values = np.asarray(sig["values"], dtype=float)
        except (TypeError, ValueError):
            raise _StructProblem("the signal values are not numeric", f"{key}.values") from None
        yield from _flatten(values, (*path, label))


def _text(value) -> str:
    """A MATLAB char value as a stripped str ("" for an empty or missing one)."""
    if value is None or (isinstance(value, np.ndarray) and value.size == 0):
        return ""
    return str(value).strip()


def _short_names(vectors) -> dict[str, np.ndarray]:
    """Last path component as the name, the dotted path where two share it."""
    counts: dict[str, int] = {}
    for p, _ in vectors:
        counts[p[-1]] = counts.get(p[-1], 0) + 1
    return {(p[-1] if counts[p[-1]] == 1 else ".".join(p)): v for p, v in vectors}
