"""Read a run folder (docs/RESULTS.md) for the reports: results.json, traces, history.

Reports only read: nothing here simulates or evaluates.  ``results.json`` is schema 3 (the
contract between the runner and the report, read through :func:`hilqual.results.
load_results` and shown in the shape of schema 2, :func:`hilqual.results.schema2`), schema 2,
or schema 1 (older run folders: what schema 2 added is then shown as "not recorded").  Every
optional key of schemas 1 and 2 may be missing.  Fields the
report reads beyond the written contract, when present: per experiment ``notes``; per metric
``input`` and ``output`` (the columns a step metric used); per run ``git_commit``,
``wall_s`` and ``reference_comparisons`` (:func:`hilqual.qualify.comparison.
reference_comparisons`).
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hilqual._git import git_commit
from hilqual.columns import TIME_COLUMN
from hilqual.errors import InputError, TraceError
from hilqual.fileio import read_json
from hilqual.qualify.text import finite
from hilqual.results import Results, results_from_document, schema2

if TYPE_CHECKING:   # pandas is imported where a trace or the history is read
    import pandas as pd


__all__ = ["RunData", "load_run", "read_document", "read_trace_columns", "read_history", "History",
           "git_commit", "read_frequency_response", "FRF_ARRAYS", "inside", "finite", "RESULTS_SCHEMAS",
           "TIME_COLUMN"]

#: results.json schemas the report reads
RESULTS_SCHEMAS = (1, 2, 3)


@dataclass
class RunData:
    """A loaded run folder."""

    run_dir: Path
    results: dict
    experiments: list[dict]
    git_commit: str = ""
    #: the typed results (schema 3, or a schema-2 document with every key the runner
    #: writes); None for a schema-1 or partial schema-2 document
    typed: Results | None = None

    @property
    def schema(self) -> int:
        """The results.json schema (1, 2 or 3)."""
        return int(self.results.get("schema", 1))

    @property
    def summary(self) -> dict:
        """``{"pass": n, "fail": n, "error": n}`` from results.json, or counted."""
        given = self.results.get("summary")
        if isinstance(given, dict) and isinstance(given.get("experiments"), dict):
            return given["experiments"]
        out = {"pass": 0, "fail": 0, "error": 0}
        for exp in self.experiments:
            out[exp.get("status", "error")] = out.get(exp.get("status", "error"), 0) + 1
        return out

    @property
    def wall_s(self) -> float | None:
        """Wall time of the run: ``wall_s`` of results.json or the sum over experiments."""
        if isinstance(self.results.get("wall_s"), (int, float)):
            return float(self.results["wall_s"])
        walls = [e.get("wall_s") for e in self.experiments]
        walls = [w for w in walls if isinstance(w, (int, float))]
        return float(sum(walls)) if walls else None

    def trace_path(self, exp: dict) -> Path | None:
        return inside(self.run_dir, exp.get("trace"))


def read_document(folder: Path, name: str, *, folder_kind: str, how: str,
                  schema_note: str = "", schemas: tuple[int, ...] = (1,)) -> dict:
    """``folder/name`` as a JSON object of one of ``schemas``, or InputError naming the file."""
    path = folder / name
    if not folder.is_dir():
        raise InputError(f"no such {folder_kind} folder", file=str(folder))
    if not path.is_file():
        raise InputError(f"no {name} in the {folder_kind} folder ({how})", file=str(path))
    try:
        document = read_json(path)
    except (OSError, ValueError) as exc:
        raise InputError(f"not valid JSON: {exc}", file=str(path)) from None
    if not isinstance(document, dict) or document.get("schema") not in schemas:
        allowed = " or ".join(str(s) for s in schemas)
        raise InputError(f"{name} schema must be {allowed}{schema_note}", file=str(path),
                         key="schema")
    return document


def load_run(run_dir: str | Path) -> RunData:
    """Load ``RUN_DIR/results.json``.

    Raises
    ------
    InputError
        No folder, no results.json, invalid JSON, schema other than 1, 2 or 3, no experiments
        list, an experiment without a string id, a schema-3 document the results model
        rejects.
    """
    run_dir = Path(run_dir)
    path = run_dir / "results.json"
    results = read_document(run_dir, "results.json", folder_kind="run",
                            how="run hilqual run-suite first", schemas=RESULTS_SCHEMAS,
                            schema_note=" (docs: results.json schema 3)")
    results, typed = _typed(results, path)
    experiments = results.get("experiments")
    if not isinstance(experiments, list) or not all(isinstance(e, dict) for e in experiments):
        raise InputError("'experiments' must be a list of objects", file=str(path),
                         key="experiments")
    for n, exp in enumerate(experiments):
        if not isinstance(exp.get("id"), str):
            raise InputError("every experiment needs a string 'id'", file=str(path),
                             key=f"experiments[{n}].id")
        exp.setdefault("criteria", [])
        exp.setdefault("metrics", {})
        for key, relative in _named_files(exp):
            problem = _outside(run_dir, relative)
            if problem:
                raise InputError(problem, file=str(path), key=f"experiments[{n}].{key}")
    commit = str(results.get("git_commit") or "")
    if not commit:
        here = git_commit()
        commit = (f"{here} (of the checkout rendering this report; results.json records none)"
                  if here else "")
    return RunData(run_dir, results, experiments, commit, typed)


def _typed(document: dict, path: Path) -> tuple[dict, Results | None]:
    """(the document the report walks, the typed results or None) of a results.json: a
    schema-3 document is read through the model (an InputError naming the key when it does
    not hold) and walked in the shape of schema 2."""
    if document["schema"] == 3:
        typed = results_from_document(document, path)
        return {**schema2(typed), "schema": 3}, typed
    if document["schema"] == 2:
        try:
            return document, results_from_document(document, path)
        except InputError:
            return document, None
    return document, None


def _named_files(exp: dict):
    """(key, path) of every file an experiment entry of results.json names."""
    yield "trace", exp.get("trace")
    traces = exp.get("traces")
    for k, relative in enumerate(traces if isinstance(traces, list) else []):
        yield f"traces[{k}]", relative
    responses = exp.get("frequency_responses")
    for k, entry in enumerate(responses if isinstance(responses, list) else []):
        if isinstance(entry, dict):
            yield f"frequency_responses[{k}].file", entry.get("file")


def _outside(run_dir: Path, relative) -> str | None:
    """Why a file results.json names is not the report's to read -- a path leading out of
    the run folder, itself or through a symbolic link -- or None."""
    if not relative:
        return None
    if not isinstance(relative, str):
        return f"a file of the run must be a path relative to the run folder, got {relative!r}"
    folder = run_dir.resolve()
    target = (run_dir / relative).resolve()
    if target == folder or folder in target.parents:
        return None
    parts = Path(relative).parts
    link = next((p for p in (run_dir.joinpath(*parts[:i]) for i in range(1, len(parts) + 1))
                 if p.is_symlink()), None)
    if link is not None:
        return (f"{relative!r} is a symbolic link ({link} -> {link.readlink()}) to {target}, "
                "outside the run folder: the report reads only the run's own files")
    return (f"{relative!r} leads outside the run folder (to {target}): the report reads only "
            "the run's own files")


def inside(run_dir: Path, relative) -> Path | None:
    """``run_dir / relative`` for a path results.json names, or None when none is named."""
    return None if not relative else run_dir / str(relative)


def read_trace_columns(path: Path, wanted) -> pd.DataFrame:
    """Read the columns of ``wanted`` that a trace file has (``time_s`` always; a name ending
    in ``*`` stands for every column it begins).

    Parquet or CSV (:mod:`hilqual.tracefile`).  Reading only the needed columns keeps
    10-minute traces cheap; a CSV parsed before is read back from
    :mod:`hilqual.report.tracecache`.

    Raises
    ------
    TraceError
        Missing file, unreadable file, no time column; the message names the file.
    """
    from hilqual.report.tracecache import cached_columns
    from hilqual.tracefile import read_trace_file, trace_file_columns

    if not path.is_file():
        raise TraceError("trace file missing", file=str(path))
    names = trace_file_columns(path)
    use = [c for c in names if c == TIME_COLUMN or c in wanted or
           any(c.startswith(w[:-1]) for w in wanted if w.endswith("*"))]
    if path.suffix.lower() == ".csv":
        frame = cached_columns(path, wanted, lambda: read_trace_file(path, use))
    else:
        frame = read_trace_file(path, use)
    if TIME_COLUMN not in frame.columns:
        raise TraceError(f"no '{TIME_COLUMN}' column", file=str(path), key=TIME_COLUMN)
    return frame


#: the arrays of a frequency-response file
FRF_ARRAYS = ("frequency_hz", "magnitude_db", "phase_deg", "coherence", "coherent")


def read_frequency_response(path: Path) -> dict:
    """A frequency-response file the runner wrote (results.json schema 2).

    Returns the document with its arrays as numpy arrays (``frequency_hz`` [Hz],
    ``magnitude_db`` [dB], ``phase_deg`` [deg], ``coherence`` [1], ``coherent`` [bool]) and
    ``bandwidth_90deg_hz``, ``bandwidth_3db_hz`` [Hz] as floats (NaN when null).

    Raises
    ------
    TraceError
        Missing or unreadable file, a missing array, arrays of different lengths.
    """
    if not path.is_file():
        raise TraceError("frequency-response file missing", file=str(path))
    try:
        document = read_json(path)
    except (OSError, ValueError) as exc:
        raise TraceError(f"cannot read the frequency response ({exc})", file=str(path)) from None
    if not isinstance(document, dict):
        raise TraceError("not a JSON object", file=str(path))
    out = dict(document)
    for key in FRF_ARRAYS:
        values = document.get(key)
        if not isinstance(values, list):
            raise TraceError(f"no '{key}' list", file=str(path), key=key)
        dtype = bool if key == "coherent" else float
        out[key] = np.array([np.nan if v is None else v for v in values], dtype=dtype)
    if len({out[key].size for key in FRF_ARRAYS}) != 1:
        raise TraceError("the arrays have different lengths", file=str(path))
    for key in ("bandwidth_90deg_hz", "bandwidth_3db_hz"):
        value = document.get(key)
        out[key] = float(value) if finite(value) else float("nan")
    return out


@dataclass
class History:
    """Metric values of the runs in ``history.sqlite`` (or why there are none: ``frame``
    None)."""

    frame: pd.DataFrame | None = None   # run, started_at, experiment, point, metric, value
    message: str = ""
    path: Path | None = None


_RUN_KEYS = ("run_id", "run", "id")
_TIME_KEYS = ("started_at", "time", "date", "created_at")


def read_history(run_dir: Path) -> History:
    """Read the suite runner's history for trend plots; never raises.

    The runner writes ``reports/history.sqlite``; this looks in the run folder,
    its parent, and the run folder's ``reports/``.  The schema is found, not assumed: a
    table with ``metric`` and ``value`` columns and an experiment and run column, joined to
    a runs table for the start time when there is one.  Anything else gives an empty
    history with a message the report shows.
    """
    for candidate in (run_dir / "history.sqlite", run_dir.parent / "history.sqlite",
                      run_dir.parent.parent / "reports" / "history.sqlite"):
        if candidate.is_file():
            path = candidate
            break
    else:
        return History(message="no history.sqlite next to the run: trends appear once the "
                               "suite runner has recorded runs")
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=2)
        try:
            frame = _history_frame(con)
        finally:
            con.close()
    except (sqlite3.Error, ValueError, KeyError) as exc:
        return History(message=f"history.sqlite not readable for trends ({exc})", path=path)
    if frame is None or frame.empty:
        return History(message="history.sqlite has no metric table this report understands",
                       path=path)
    return History(frame, "", path)


def _columns(con, table: str) -> list[str]:
    return [row[1] for row in con.execute(f'PRAGMA table_info("{table}")')]


def _history_frame(con) -> pd.DataFrame | None:
    import pandas as pd

    tables = [r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")]
    cols = {t: _columns(con, t) for t in tables}
    metric_table = next((t for t in tables if {"metric", "value"} <= set(cols[t])
                         and any(k in cols[t] for k in ("experiment", "experiment_id"))), None)
    if metric_table is None:
        return None
    mc = cols[metric_table]
    exp_col = "experiment" if "experiment" in mc else "experiment_id"
    run_col = next((k for k in _RUN_KEYS if k in mc), None)
    if run_col is None:
        return None
    point = '"point"' if "point" in mc else "0"
    frame = pd.read_sql_query(
        f'SELECT "{run_col}" AS run, "{exp_col}" AS experiment, {point} AS point, metric, '
        f'value FROM "{metric_table}"', con)
    run_table = next((t for t in tables if t != metric_table
                      and any(k in cols[t] for k in _RUN_KEYS)
                      and any(k in cols[t] for k in _TIME_KEYS)), None)
    if run_table is not None:
        rc = cols[run_table]
        rkey = next(k for k in _RUN_KEYS if k in rc)
        tkey = next(k for k in _TIME_KEYS if k in rc)
        runs = pd.read_sql_query(f'SELECT "{rkey}" AS run, "{tkey}" AS started_at '
                                 f'FROM "{run_table}"', con)
        frame = frame.merge(runs, on="run", how="left")
    else:
        frame["started_at"] = frame["run"].astype(str)
    frame["value"] = pd.to_numeric(frame["value"], errors="coerce")
    return frame.dropna(subset=["value"])


