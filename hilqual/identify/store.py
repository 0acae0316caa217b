"""The evaluations of an identification on disk: one SQLite row per evaluated parameter vector.

``<out>/evaluations.sqlite`` holds

- ``meta(key, value)``: the last run's fingerprint, spec (JSON) and hilqual version;
- ``evaluations(fingerprint, vector, z, parameter_values, objective, terms, metrics, health,
  errors, wall_s)``, primary key ``(fingerprint, vector)``: ``vector`` is the unit-cube vector's
  float64 bytes in hex (:func:`hilqual.identify.evaluate.vector_key`), the JSON columns what
  the evaluation found.

Each row is committed as it arrives (an evaluation takes a second or so; a commit a
millisecond), so an interruption loses nothing that finished.  The fingerprint covers what an
evaluation's result depends on -- the parameters and their ranges, the training figures and
seeds, the rig, figures, experiment and environment files, the hilqual source -- and nothing
else, so a run with a larger budget or another optimiser seed reuses every vector it meets
again, and a run of a changed spec (or of changed code) in the same folder never reads a stale
row.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

from hilqual._sqlite import open_out_store, write_meta
from hilqual.identify.evaluate import Evaluation

__all__ = ["DB_NAME", "open_store", "write_meta", "write_evaluation", "read_evaluations",
           "count_evaluations"]

DB_NAME = "evaluations.sqlite"
#: ``PRAGMA user_version`` of the evaluation database
SCHEMA_VERSION = 1

#: the rows' table (beside :data:`hilqual._sqlite.META_TABLE`)
_TABLE = """CREATE TABLE IF NOT EXISTS evaluations (
    fingerprint TEXT NOT NULL,
    vector TEXT NOT NULL,
    z TEXT NOT NULL,
    parameter_values TEXT NOT NULL,
    objective REAL NOT NULL,
    terms TEXT NOT NULL,
    metrics TEXT NOT NULL,
    health TEXT NOT NULL,
    errors TEXT NOT NULL,
    wall_s REAL NOT NULL,
    PRIMARY KEY (fingerprint, vector)
);
"""


def open_store(out: Path) -> sqlite3.Connection:
    """Open (creating it if needed) the evaluation database in ``out`` (hilqual's one
    :func:`hilqual._sqlite.open_out_store`: a file of another schema is refused, naming it)."""
    return open_out_store(out / DB_NAME, table=_TABLE, version=SCHEMA_VERSION,
                          what="identification")


def write_evaluation(connection: sqlite3.Connection, fingerprint: str,
                     evaluation: Evaluation) -> None:
    """Commit one evaluation (replacing a row of the same vector)."""
    with connection:
        connection.execute(
            "INSERT OR REPLACE INTO evaluations VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (fingerprint, evaluation.key, json.dumps(evaluation.z),
             json.dumps(evaluation.values), float(evaluation.objective),
             json.dumps(evaluation.terms), json.dumps(evaluation.metrics),
             json.dumps(evaluation.health), json.dumps(evaluation.errors), evaluation.wall_s))


def _decode(row) -> Evaluation:
    return Evaluation(key=row[0], z=json.loads(row[1]), values=json.loads(row[2]),
                      objective=row[3], terms=json.loads(row[4]), metrics=json.loads(row[5]),
                      health=json.loads(row[6]), errors=json.loads(row[7]), wall_s=row[8])


def read_evaluations(connection: sqlite3.Connection, fingerprint: str,
                     keys=None) -> dict[str, Evaluation]:
    """The stored evaluations of ``fingerprint`` by vector key (only ``keys`` when given)."""
    query = ("SELECT vector, z, parameter_values, objective, terms, metrics, health, errors, "
             "wall_s FROM evaluations WHERE fingerprint = ?")
    if keys is None:
        rows = connection.execute(query, (fingerprint,))
        return {row[0]: _decode(row) for row in rows}
    found = {}
    for key in dict.fromkeys(keys):
        row = connection.execute(query + " AND vector = ?", (fingerprint, key)).fetchone()
        if row is not None:
            found[key] = _decode(row)
    return found


def count_evaluations(path: Path, fingerprint: str | None = None) -> int:
    """How many evaluations a folder's store holds (of one fingerprint, or all)."""
    if not (path / DB_NAME).is_file():
        return 0
    connection = sqlite3.connect(path / DB_NAME, timeout=30.0)
    try:
        if fingerprint is None:
            return connection.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0]
        return connection.execute("SELECT COUNT(*) FROM evaluations WHERE fingerprint = ?",
                                  (fingerprint,)).fetchone()[0]
    finally:
        connection.close()
