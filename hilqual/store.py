"""hilqual's results on disk: the SQLite files of the run history and of each sweep's samples
(one schema each, one file per history and per sweep folder).

Both go through :func:`open_database` (:mod:`hilqual._sqlite`): the file's parent is created,
a database another process holds locked is waited for with a message saying which file and for
how long (``--history-wait``), a file that is not a database or holds another schema is an
input error naming it, and the schema is created in one transaction.

**The run history** (``reports/history.sqlite``, ``PRAGMA user_version = 2``)::

    runs(run_id TEXT PRIMARY KEY, started_at TEXT, finished_at TEXT, hilqual_version TEXT,
         rig_name TEXT, rig_sha256 TEXT, rig_file_sha256 TEXT, catalogue_sha256 TEXT,
         seeds TEXT (JSON list), partial INTEGER (0|1), overrides TEXT (JSON),
         gate TEXT 'pass'|'fail', exit_code INTEGER, approved INTEGER (0|1))
    metrics(run_id TEXT, experiment TEXT, point INTEGER, seed INTEGER, metric TEXT,
            value REAL, unit TEXT)
    verdicts(run_id TEXT, experiment TEXT, figure TEXT, metric TEXT, kind TEXT,
             verdict TEXT, measured TEXT (JSON), reason TEXT, provenance TEXT, seeds TEXT)

A run is inserted in one transaction (``with connection``): an interrupted insert rolls
back, so the history only ever holds whole runs.  The **baseline** of the regression check is
the last *accepted* run with the same rig file (SHA-256 of the file as written), the same
catalogue contents (its experiment files and the figures file) and the same seeds, that was a
*full* run (no ``-k``, no ids) without ``--set`` overrides.  Accepted = its gate passed, or it
was approved (``hilqual approve``).  A partial or overridden run is compared with the baseline
but never becomes one.  A history of another schema (1, written by hilqual 0.1) is refused.

**Sweep samples** (``<out>/samples.sqlite``):

- ``meta(key, value)``: the sweep's fingerprint, spec (JSON), experiment id, metric units;
- ``samples(idx PRIMARY KEY, grid_point, noise_seed, overrides, parameter_values, metrics,
  reasons, verdicts, error, wall_s, trace)``: JSON text columns, one row per finished sample.

Rows are committed in small transactions (:class:`SampleWriter`: every ``batch`` rows or
``max_delay_s`` seconds), so an interruption loses at most the rows of one batch, and a run
with the same spec and folder skips every committed sample (:func:`done_indices`).  Memory
stays flat: nothing is kept after it is written.
"""

from __future__ import annotations

import json
import math
import sqlite3
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterator

from hilqual._sqlite import (DEFAULT_WAIT_S, HistoryLocked, LockWait, _stderr,
                             database_problem, is_locked, open_database, open_out_store,
                             while_locked, write_meta)
from hilqual.errors import InputError

if TYPE_CHECKING:  # the run history reads a Results; a sweep's samples need none
    from hilqual.results import Results

__all__ = ["open_database", "database_problem", "while_locked", "is_locked", "HistoryLocked",
           "DEFAULT_WAIT_S", "SCHEMA", "SCHEMA_VERSION", "connect", "record_run",
           "baseline_from_history", "baseline_from_results", "metric_history", "mark_approved",
           "DB_NAME", "open_store", "read_meta", "check_fingerprint", "write_meta",
           "done_indices", "SampleWriter", "iter_rows"]


# ------------------------------------------------------------------------- the run history
SCHEMA_VERSION = 2
SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    run_id TEXT PRIMARY KEY, started_at TEXT NOT NULL, finished_at TEXT NOT NULL,
    hilqual_version TEXT, rig_name TEXT NOT NULL, rig_sha256 TEXT NOT NULL,
    rig_file_sha256 TEXT NOT NULL, catalogue_sha256 TEXT NOT NULL, seeds TEXT NOT NULL,
    partial INTEGER NOT NULL, overrides TEXT NOT NULL, gate TEXT NOT NULL,
    exit_code INTEGER NOT NULL, approved INTEGER NOT NULL DEFAULT 0);
CREATE TABLE IF NOT EXISTS metrics (
    run_id TEXT NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE, experiment TEXT NOT NULL,
    point INTEGER NOT NULL, seed INTEGER NOT NULL, metric TEXT NOT NULL, value REAL, unit TEXT,
    PRIMARY KEY (run_id, experiment, point, seed, metric));
CREATE TABLE IF NOT EXISTS verdicts (
    run_id TEXT NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE, experiment TEXT NOT NULL,
    figure TEXT NOT NULL, metric TEXT NOT NULL, kind TEXT, verdict TEXT, measured TEXT,
    reason TEXT, provenance TEXT, seeds TEXT);
CREATE INDEX IF NOT EXISTS runs_by_rig ON runs (rig_name, rig_file_sha256, started_at);
"""


def connect(path: str | Path, *, timeout_s: float = DEFAULT_WAIT_S, notify=_stderr,
            wait: LockWait | None = None) -> sqlite3.Connection:
    """Open (and create) the run history; refuse another schema; wait for a lock."""
    connection = open_database(path, schema=SCHEMA, version=SCHEMA_VERSION, what="history",
                               key="--history", timeout_s=timeout_s, notify=notify, wait=wait)
    connection.execute("PRAGMA foreign_keys = ON")
    return connection


def _metric_rows(results: Results) -> Iterator[tuple]:
    for exp in results.experiments:
        for name, entry in exp.metrics.items():
            for seed, value in zip(results.seeds, entry.per_seed):
                values = value if isinstance(value, list) else [value]
                for point, v in enumerate(values):
                    yield (results.run_id, exp.id, point, seed, name, v, entry.unit)


def _run_rows(results: Results, finished_at: str, exit_code: int):
    rig, catalogue = results.rig, results.catalogue
    run = (results.run_id, results.started_at, finished_at,
           results.hilqual_version, rig.name, rig.sha256, rig.file_sha256,
           catalogue.sha256, json.dumps(results.seeds),
           int(bool(catalogue.partial)),  # any --set, rig or experiment key: no baseline
           json.dumps({**rig.overrides, **catalogue.overrides}, sort_keys=True),
           results.gate.verdict, exit_code)
    verdicts = [(results.run_id, exp.id, c.figure, c.metric, c.kind, c.verdict,
                 json.dumps(c.measured), c.reason, c.provenance,
                 json.dumps([s.verdict for s in c.seeds]))
                for exp in results.experiments for c in exp.criteria]
    return run, list(_metric_rows(results)), verdicts


def record_run(path: str | Path, results: Results, *, finished_at: str, exit_code: int,
               timeout_s: float = DEFAULT_WAIT_S, notify=_stderr) -> None:
    """Append one run (its typed results) to the history, in one transaction.

    The transaction takes the write lock first (``BEGIN IMMEDIATE``); a history locked by
    another process is waited for up to ``timeout_s`` with a message (:func:`while_locked`).
    Any failure (locked, disk full, I/O error) rolls the whole run back: the history holds
    whole runs only.

    Raises
    ------
    HistoryLocked, InputError, sqlite3.Error, OSError
    """
    run, metrics, verdicts = _run_rows(results, finished_at, exit_code)
    wait = LockWait(path, timeout_s, notify=notify)
    connection = connect(path, timeout_s=timeout_s, wait=wait)
    connection.isolation_level = None  # explicit BEGIN / COMMIT below

    def _insert(left: float) -> None:
        connection.execute(f"PRAGMA busy_timeout = {int(left * 1000)}")
        connection.execute("BEGIN IMMEDIATE")
        try:
            connection.execute("INSERT INTO runs VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,0)", run)
            connection.executemany("INSERT INTO metrics VALUES (?,?,?,?,?,?,?)", metrics)
            connection.executemany("INSERT INTO verdicts VALUES (?,?,?,?,?,?,?,?,?,?)",
                                   verdicts)
            connection.execute("COMMIT")
        except BaseException:
            if connection.in_transaction:
                connection.execute("ROLLBACK")
            raise

    try:
        wait.run(_insert)
    finally:
        connection.close()


def _query(path: str | Path, read, timeout_s: float = DEFAULT_WAIT_S):
    """``read(connection)`` on the history, the whole of it waiting for a lock
    (:class:`LockWait`: one message, one deadline)."""
    wait = LockWait(path, timeout_s)
    connection = connect(path, timeout_s=timeout_s, wait=wait)

    def _attempt(left: float):
        connection.execute(f"PRAGMA busy_timeout = {int(left * 1000)}")
        return read(connection)

    try:
        return wait.run(_attempt)
    except sqlite3.DatabaseError as exc:  # a damaged file (a lock is waited for by wait.run)
        if is_locked(exc):
            raise
        raise InputError(f"cannot read the history: {exc} (move the damaged file aside, or "
                         "give --history another)", file=str(path), key="--history") from None
    finally:
        connection.close()


def mark_approved(path: str | Path, run_id: str) -> bool:
    """Mark a run of the history approved (it may become the baseline); False if absent."""
    if not Path(path).is_file():
        return False

    def _mark(connection) -> bool:
        with connection:
            return bool(connection.execute("UPDATE runs SET approved = 1 WHERE run_id = ?",
                                           (run_id,)).rowcount)

    return _query(path, _mark)


def _as_baseline(rows) -> dict[tuple, float]:
    return {(e, int(p), int(s), m): (math.nan if v is None else float(v))
            for e, p, s, m, v in rows}


def baseline_from_history(path: str | Path, *, rig_file_sha256: str, catalogue_sha256: str,
                          seeds, timeout_s: float = DEFAULT_WAIT_S
                          ) -> tuple[dict | None, dict[tuple, float]]:
    """({run_id, started_at, source}, {(experiment, point, seed, metric): value}) of the last
    accepted full run with this rig file, catalogue and seeds, or (None, {})."""
    if not Path(path).is_file():
        return None, {}

    def _read(connection):
        row = connection.execute(
            "SELECT run_id, started_at FROM runs WHERE rig_file_sha256 = ? AND "
            "catalogue_sha256 = ? AND seeds = ? AND partial = 0 AND overrides = '{}' AND "
            "(gate = 'pass' OR approved = 1) ORDER BY finished_at DESC, rowid DESC LIMIT 1",
            (rig_file_sha256, catalogue_sha256, json.dumps(list(seeds)))).fetchone()
        if row is None:
            return None, {}
        rows = connection.execute(
            "SELECT experiment, point, seed, metric, value FROM metrics WHERE run_id = ?",
            (row[0],)).fetchall()
        return {"run_id": row[0], "started_at": row[1], "source": "history"}, _as_baseline(rows)

    return _query(path, _read, timeout_s)


def baseline_from_results(path: str | Path) -> tuple[dict, dict[tuple, float]]:
    """The baseline in a results.json file (``--baseline PATH``; schema 3, or 2)."""
    from hilqual.results import load_results

    results = load_results(path)
    rows = [(exp_id, point, seed, name, v) for (run_id, exp_id, point, seed, name, v, _unit)
            in _metric_rows(results)]
    info = {"run_id": results.run_id, "started_at": results.started_at, "source": "file"}
    return info, _as_baseline(rows)


def metric_history(path: str | Path, experiment: str | None = None,
                   metric: str | None = None) -> list[dict[str, Any]]:
    """Rows of (run, time, rig, gate, experiment, point, seed, metric, value, unit), oldest first.

    ``experiment`` and ``metric`` match as ``-k`` does: a substring or a glob.
    """
    import fnmatch

    if not Path(path).is_file():
        return []
    sql = ("SELECT r.run_id, r.started_at, r.rig_name, r.gate, m.experiment, m.point, "
           "m.seed, m.metric, m.value, m.unit FROM metrics m JOIN runs r USING (run_id) "
           "ORDER BY r.started_at, r.rowid, m.experiment, m.point, m.seed, m.metric")
    keys = ("run_id", "started_at", "rig", "gate", "experiment", "point", "seed",
            "metric", "value", "unit")
    rows = _query(path, lambda c: [dict(zip(keys, row)) for row in c.execute(sql)])

    def matches(value: str, pattern: str | None) -> bool:
        return not pattern or pattern in value or fnmatch.fnmatchcase(value, pattern)

    return [r for r in rows if matches(r["experiment"], experiment) and matches(r["metric"], metric)]


# ------------------------------------------------------------------------- sweep samples
DB_NAME = "samples.sqlite"

#: the rows' table (beside :data:`hilqual._sqlite.META_TABLE`)
SAMPLES_TABLE = """CREATE TABLE IF NOT EXISTS samples (
    idx INTEGER PRIMARY KEY,
    grid_point INTEGER NOT NULL,
    noise_seed INTEGER NOT NULL,
    overrides TEXT NOT NULL,
    parameter_values TEXT NOT NULL,
    metrics TEXT NOT NULL,
    reasons TEXT NOT NULL,
    verdicts TEXT NOT NULL,
    error TEXT,
    wall_s REAL NOT NULL,
    trace TEXT
);
"""


def open_store(out: Path) -> sqlite3.Connection:
    """Open (creating it if needed) the sweep database in ``out``."""
    return open_out_store(Path(out) / DB_NAME, table=SAMPLES_TABLE, version=1,
                          what="sweep samples", legacy_version=0)


def read_meta(path: Path) -> dict[str, str]:
    """The ``meta`` table of an existing sweep database ({} when there is none)."""
    if not (path / DB_NAME).is_file():
        return {}
    connection = sqlite3.connect(path / DB_NAME, timeout=30.0)
    try:
        return dict(connection.execute("SELECT key, value FROM meta"))
    except sqlite3.DatabaseError:
        return {}
    finally:
        connection.close()


def check_fingerprint(out: Path, fingerprint: str) -> None:
    """Refuse to mix samples of different sweeps in one folder (InputError, nothing written)."""
    meta = read_meta(out)
    if meta and meta.get("fingerprint") != fingerprint:
        raise InputError("the folder holds the samples of a different sweep (spec, experiment "
                         "or rig changed); give another --out or delete it",
                         file=str(out / DB_NAME), key="--out")


def done_indices(connection: sqlite3.Connection) -> set[int]:
    """Indices of the samples already committed."""
    return {row[0] for row in connection.execute("SELECT idx FROM samples")}


class SampleWriter:
    """Buffer finished samples and commit them every ``batch`` rows or ``max_delay_s``."""

    def __init__(self, connection: sqlite3.Connection, batch: int = 16, max_delay_s: float = 1.0):
        self.connection = connection
        self.batch = batch
        self.max_delay_s = max_delay_s
        self.pending: list[tuple] = []
        self.last = time.monotonic()
        self.written = 0

    def add(self, result) -> None:
        """Queue one :class:`hilqual.sweep.task.SampleResult`."""
        self.pending.append((
            result.index, result.grid_point, result.noise_seed,
            json.dumps(result.overrides), json.dumps(result.values),
            json.dumps(result.metrics), json.dumps(result.reasons),
            json.dumps(result.verdicts), result.error, result.wall_s, result.trace))
        if len(self.pending) >= self.batch or time.monotonic() - self.last > self.max_delay_s:
            self.flush()

    def flush(self) -> None:
        if self.pending:
            with self.connection:
                self.connection.executemany(
                    "INSERT OR REPLACE INTO samples VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    self.pending)
            self.written += len(self.pending)
            self.pending.clear()
        self.last = time.monotonic()


def iter_rows(connection: sqlite3.Connection) -> Iterator[dict]:
    """Every committed sample in index order, its JSON columns decoded (one row at a time)."""
    cursor = connection.execute(
        "SELECT idx, grid_point, noise_seed, overrides, parameter_values, metrics, reasons, "
        "verdicts, error, wall_s, trace FROM samples ORDER BY idx")
    for row in cursor:
        yield {"index": row[0], "grid_point": row[1], "noise_seed": row[2],
               "overrides": json.loads(row[3]), "values": json.loads(row[4]),
               "metrics": json.loads(row[5]), "reasons": json.loads(row[6]),
               "verdicts": json.loads(row[7]), "error": row[8], "wall_s": row[9],
               "trace": row[10]}
