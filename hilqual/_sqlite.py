"""Opening hilqual's SQLite files safely (the history and sweep samples of :mod:`hilqual.store`).

- :func:`open_database`: the parent folder is made, a file that is not a database or holds
  another schema is an :class:`~hilqual.errors.InputError` naming it and the option, the
  schema is created in one transaction;
- :class:`LockWait`: a file another process holds locked (``BEGIN EXCLUSIVE`` in a shell,
  another run committing) is waited for up to a deadline -- silently for half a second, then
  saying which file and for how long -- and :class:`HistoryLocked` when the time is up;
- :func:`database_problem`: the read-only check, before a run, that the run can be recorded
  at its end (nothing is created);
- :func:`open_out_store`, :func:`write_meta`: the store of an ``--out`` folder (sweep samples,
  identification evaluations): a ``meta(key, value)`` table beside the rows, in WAL mode.
"""

from __future__ import annotations

import sqlite3
import time
from pathlib import Path

from hilqual.errors import InputError

__all__ = ["HistoryLocked", "DEFAULT_WAIT_S", "is_locked", "LockWait", "while_locked",
           "open_database", "database_problem", "META_TABLE", "open_out_store", "write_meta"]


class HistoryLocked(InputError):
    """A database another process holds locked for longer than we were willing to wait."""


#: How long a locked history is waited for unless ``--history-wait`` says otherwise [s].
DEFAULT_WAIT_S = 30.0
#: The first, silent wait on a lock [s]: a lock held this briefly is another run's commit.
_QUIET_WAIT_S = 0.5


def _stderr(message: str) -> None:
    import sys

    print(message, file=sys.stderr, flush=True)


def is_locked(exc: BaseException) -> bool:
    """SQLite's "database is locked" / "database is busy" (SQLITE_BUSY, SQLITE_LOCKED)."""
    text = str(exc).lower()
    return isinstance(exc, sqlite3.OperationalError) and ("locked" in text or "busy" in text)


class LockWait:
    """Waiting for a lock another process holds on ``path``, up to ``timeout_s`` in all.

    :meth:`run` calls ``action(busy_timeout_s)``: the first ``_QUIET_WAIT_S`` are waited
    silently (another run committing); then ``notify`` says once which file is locked and how
    long it is waited for, and the action is tried again with the time left.  Every action
    run through one LockWait shares its deadline.  An action must be safe to repeat (one
    transaction, rolled back when it fails).
    """

    def __init__(self, path: str | Path, timeout_s: float = DEFAULT_WAIT_S, *,
                 what: str = "history", key: str = "--history", notify=_stderr):
        self.path, self.timeout_s, self.what, self.key = Path(path), timeout_s, what, key
        self.notify, self.announced = notify, False
        self.deadline = time.monotonic() + timeout_s

    def remaining(self) -> float:
        return max(self.deadline - time.monotonic(), 0.0)

    def run(self, action):
        """``action``'s result.  Raises HistoryLocked when the time is up (names the file,
        the time waited and the option)."""
        while True:
            left = self.remaining()
            try:
                return action(left if self.announced else min(_QUIET_WAIT_S, left))
            except sqlite3.OperationalError as exc:
                if not is_locked(exc):
                    raise
            if self.remaining() <= 0.0:
                raise HistoryLocked(f"{self.what} database still locked by another process "
                                    f"after waiting {self.timeout_s:g} s", file=str(self.path),
                                    key=self.key) from None
            if not self.announced:
                self.announced = True
                self.notify(f"hilqual: the {self.what} {self.path} is locked by another "
                            f"process (a run recording, or an open sqlite3 shell); waiting up "
                            f"to {self.timeout_s:g} s (--history-wait SECONDS to change)")


def while_locked(path: str | Path, action, *, timeout_s: float = DEFAULT_WAIT_S,
                 what: str = "history", key: str = "--history", notify=_stderr):
    """``action(busy_timeout_s)`` through a new :class:`LockWait`."""
    return LockWait(path, timeout_s, what=what, key=key, notify=notify).run(action)


def _open(path: Path, *, schema: str, version: int, what: str, key: str, busy_timeout_s: float,
          legacy_version: int | None) -> sqlite3.Connection:
    connection = sqlite3.connect(path, timeout=busy_timeout_s)
    try:
        found = connection.execute("PRAGMA user_version").fetchone()[0]
        tables = {r[0] for r in connection.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table'")}
        if tables and found not in (version, legacy_version):
            raise InputError(f"{what} database of schema {found or 1}, this hilqual writes "
                             f"schema {version}: move the file aside or give {key} another",
                             file=str(path), key=key)
        if not tables:
            with connection:
                connection.executescript(schema)
                connection.execute(f"PRAGMA user_version = {version}")
    except BaseException:
        connection.close()
        raise
    return connection


def open_database(path: str | Path, *, schema: str, version: int, what: str, key: str,
                  timeout_s: float = DEFAULT_WAIT_S, legacy_version: int | None = None,
                  notify=_stderr, wait: LockWait | None = None) -> sqlite3.Connection:
    """Open (and create) a hilqual SQLite file of ``schema`` at ``version``.

    ``legacy_version``: a ``user_version`` also accepted (a file written before versions were
    recorded).  A file locked by another process is waited for up to ``timeout_s``, saying
    so through ``notify`` (:class:`LockWait`; ``wait``: one shared with later steps); the
    connection's own busy timeout is then ``timeout_s`` too.

    Raises
    ------
    InputError
        Not a database, a database of another schema, or a path where no database can be
        created (names the file and ``key``).
    HistoryLocked
        Locked by another process for longer than ``timeout_s``.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.exists() and not path.is_file():
            raise InputError(f"not a hilqual {what} database: not a regular file",
                             file=str(path), key=key)
        wait = wait or LockWait(path, timeout_s, what=what, key=key, notify=notify)
        connection = wait.run(
            lambda left: _open(path, schema=schema, version=version, what=what, key=key,
                               busy_timeout_s=left, legacy_version=legacy_version))
    except (InputError, KeyboardInterrupt):
        raise
    except sqlite3.DatabaseError as exc:
        if "unable to open" in str(exc):
            raise InputError(f"cannot open or create the {what} database ({exc})",
                             file=str(path), key=key) from None
        raise InputError(f"not a hilqual {what} database ({exc})", file=str(path),
                         key=key) from None
    except OSError as exc:
        raise InputError(f"cannot create the {what} database: {exc.strerror or exc}",
                         file=str(path), key=key) from None
    connection.execute(f"PRAGMA busy_timeout = {int(timeout_s * 1000)}")
    return connection


def database_problem(path: str | Path, *, schema_version: int, what: str = "history",
                     key: str = "--history", timeout_s: float = DEFAULT_WAIT_S,
                     notify=_stderr) -> None:
    """Check, writing nothing, that a run can be recorded in ``path`` at the end.

    An existing file must be an undamaged database (SQLite's ``quick_check``: every page
    read once, milliseconds for a history of thousands of runs) of ``schema_version``
    (read-only check, waiting for a lock as :func:`open_database` does); a missing one must
    be creatable.

    Raises
    ------
    InputError, HistoryLocked
    """
    from hilqual.fileio import output_folder_problem

    path = Path(path)
    if not path.exists():
        problem = ("is a dangling symbolic link" if path.is_symlink() else
                   output_folder_problem(path.parent))
        if problem:
            raise InputError(f"the {what} database cannot be created: {path.parent} {problem}"
                             if not path.is_symlink() else f"the {what} database {problem}",
                             file=str(path), key=key)
        return
    if not path.is_file():
        raise InputError(f"not a hilqual {what} database: not a regular file", file=str(path),
                         key=key)

    def _check(wait: float) -> None:
        connection = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=wait)
        try:
            found = connection.execute("PRAGMA user_version").fetchone()[0]
            tables = {r[0] for r in connection.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'")}
            damage = [r[0] for r in connection.execute("PRAGMA quick_check(3)")]
        finally:
            connection.close()
        if damage != ["ok"]:
            raise sqlite3.DatabaseError(f"database disk image is malformed: {'; '.join(damage)}")
        if tables and found != schema_version:
            raise InputError(f"{what} database of schema {found or 1}, this hilqual writes "
                             f"schema {schema_version}: move the file aside or give {key} "
                             "another", file=str(path), key=key)

    try:
        while_locked(path, _check, timeout_s=timeout_s, what=what, key=key, notify=notify)
    except sqlite3.DatabaseError as exc:
        raise InputError(f"not a hilqual {what} database ({exc})", file=str(path),
                         key=key) from None
    except OSError as exc:
        raise InputError(f"cannot read the {what} database: {exc.strerror or exc}",
                         file=str(path), key=key) from None


#: the ``meta(key, value)`` table of an ``--out`` folder's store (what the rows belong to)
META_TABLE = "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);\n"


def open_out_store(path: str | Path, *, table: str, version: int, what: str,
                   legacy_version: int | None = None) -> sqlite3.Connection:
    """Open (creating it if needed) the store of an ``--out`` folder at ``path``.

    Its schema is :data:`META_TABLE` and ``table`` (the rows' ``CREATE TABLE``), opened as
    :func:`open_database` does (errors name ``--out``) and switched to WAL, so rows committed
    one by one while a reader looks cost little.
    """
    connection = open_database(path, schema=META_TABLE + table, version=version, what=what,
                               key="--out", legacy_version=legacy_version)
    connection.execute("PRAGMA journal_mode=WAL")
    return connection


def write_meta(connection: sqlite3.Connection, meta: dict[str, str]) -> None:
    """Set ``meta`` rows of an ``--out`` store (replacing keys it holds), in one transaction."""
    with connection:
        connection.executemany("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)",
                               sorted(meta.items()))
