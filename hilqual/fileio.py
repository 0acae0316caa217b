"""Writing files so that no reader ever sees half of one, and reading only regular files.

Every output file of hilqual (results.json, junit.xml, traces, frequency responses, reports,
approved verdicts, sweep summaries and plots) is written to a unique temporary file in the
same folder (``mkstemp``: ``O_CREAT | O_EXCL``, so never a file or a link that was there
before), flushed and fsynced, then renamed over the destination (``os.replace``) and the
folder fsynced: an interruption, a kill or a full disk leaves the old file or none, never a
truncated one, and a symlink placed at the destination is replaced, not followed.  A
temporary file is removed when the write fails.

Inputs are read with :func:`read_regular`: a FIFO, a device or a folder named like an input
file is refused at once (opened non-blocking, checked with ``fstat``), never waited on.  A JSON
input (:func:`read_json`) nested deeper than Python's parser can follow is a ``ValueError``
naming the problem, as any other malformed document.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import secrets
import stat
import sys
import tempfile
from pathlib import Path
from typing import IO, Iterator

__all__ = ["write_atomic", "atomic_file", "read_regular", "read_regular_text", "read_json",
           "not_a_regular_file", "NotARegularFile", "first_existing_parent",
           "output_folder_problem", "LinkInPath", "open_folder_without_links",
           "remove_leftovers"]


class NotARegularFile(OSError):
    """An input path that is a FIFO, a device, a socket or a folder, not a file."""


def _fsync_folder(folder: Path) -> None:
    """Make a rename in ``folder`` durable (POSIX; a no-op where folders cannot be opened)."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:  # pragma: no cover - non-POSIX
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - file systems without folder fsync
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_file(path: str | Path, mode: str = "w", *, no_links: bool = False) -> Iterator[IO]:
    """An open temporary file beside ``path`` that becomes ``path`` when the block ends.

    ``mode`` is ``"w"`` (UTF-8 text) or ``"wb"``.  On success the file is flushed, fsynced,
    made world-readable (``mkstemp`` creates 0600) and renamed over ``path``; on any exception
    (a full disk, an interrupt) the temporary file is removed and ``path`` is untouched.

    ``no_links``: ``path`` is absolute and resolved (no symbolic link in it when the caller
    resolved it); its folder is reached component by component without following a link
    (:func:`open_folder_without_links`), and the file is made and renamed inside that
    folder, so a folder swapped for a link meanwhile (a run's ``traces/``, its ``--out``)
    is refused (:class:`LinkInPath`) and nothing is written through it.
    """
    path = Path(path)
    if no_links:
        with _atomic_in_folder(path, mode) as handle:
            yield handle
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_folder(path.parent)


def write_atomic(path: str | Path, data: str | bytes, *, no_links: bool = False) -> Path:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` through :func:`atomic_file`."""
    with atomic_file(path, "wb" if isinstance(data, bytes) else "w", no_links=no_links) as handle:
        handle.write(data)
    return Path(path)


class LinkInPath(OSError):
    """A folder on the way to an output that is a symbolic link (placed after the run began)."""


_FOLDER_NOFOLLOW = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_NOFOLLOW", 0)


def _step(fd: int, name: str, here: Path) -> int:
    """The folder ``name`` inside the open folder ``fd`` (made if missing), not a link."""
    for attempt in (0, 1):
        try:
            return os.open(name, _FOLDER_NOFOLLOW, dir_fd=fd)
        except FileNotFoundError:
            if attempt:
                raise
            with contextlib.suppress(FileExistsError):
                os.mkdir(name, dir_fd=fd)
        except OSError as exc:
            if exc.errno in (errno.ELOOP, errno.ENOTDIR) and os.path.islink(here):
                raise LinkInPath(errno.ELOOP, f"{here} is a symbolic link (to "
                                 f"{os.readlink(here)}), placed after the run began: nothing "
                                 "is written through it", str(here)) from None
            raise
    raise AssertionError("unreachable")  # pragma: no cover


def open_folder_without_links(folder: str | Path) -> int:
    """A descriptor of the absolute ``folder``, made where missing, reached from the root
    without following a symbolic link at any component (``O_NOFOLLOW``).

    Raises LinkInPath when a component is a link."""
    folder = Path(os.path.abspath(folder))
    fd = os.open(folder.anchor, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    here = Path(folder.anchor)
    try:
        for name in folder.parts[1:]:
            here = here / name
            step = _step(fd, name, here)
            os.close(fd)
            fd = step
    except BaseException:
        os.close(fd)
        raise
    return fd


@contextlib.contextmanager
def _atomic_in_folder(path: Path, mode: str) -> Iterator[IO]:
    """:func:`atomic_file` with ``no_links``: made and renamed relative to the folder's fd."""
    folder = open_folder_without_links(path.parent)
    tmp = f".{path.name}.{secrets.token_hex(4)}.tmp"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0),
                     0o600, dir_fd=folder)
        try:
            with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as handle:
                yield handle
                handle.flush()
                os.fsync(handle.fileno())
                os.fchmod(handle.fileno(), 0o644)
            os.replace(tmp, path.name, src_dir_fd=folder, dst_dir_fd=folder)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp, dir_fd=folder)
            raise
        with contextlib.suppress(OSError):
            os.fsync(folder)
    finally:
        os.close(folder)


def remove_leftovers(paths) -> None:
    """Remove the temporary files a write of any of ``paths`` (or of a file named after one's
    stem: ``NAME.*``) left behind when its process was killed mid-write (``.NAME.*.tmp``)."""
    import glob

    for path in paths:
        if path is None:
            continue
        path = Path(path)
        for left in glob.glob(os.path.join(glob.escape(str(path.parent)),
                                           f".{glob.escape(path.stem)}.*.tmp")):
            with contextlib.suppress(OSError):
                os.unlink(left)


def read_regular(path: str | Path) -> bytes:
    """The bytes of the regular file at ``path``.

    Raises
    ------
    FileNotFoundError, PermissionError, OSError
        As ``open`` does.
    NotARegularFile
        ``path`` is a FIFO, a device, a socket or a folder: refused without waiting for a
        writer (the file is opened with ``O_NONBLOCK`` and checked with ``fstat``).
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    fd = os.open(path, flags)
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise NotARegularFile(errno.EINVAL, f"not a regular file: it is {_kind(mode)}",
                                  str(path))
        chunks = []
        while chunk := os.read(fd, 1 << 20):
            chunks.append(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)


def _kind(mode: int) -> str:
    return ("a FIFO (named pipe)" if stat.S_ISFIFO(mode) else
            "a folder" if stat.S_ISDIR(mode) else
            "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else
            "a socket" if stat.S_ISSOCK(mode) else "not a regular file")


def not_a_regular_file(path: str | Path) -> str | None:
    """Why ``path`` (followed if a link) cannot be read as a file -- "not a regular file: it
    is a FIFO (named pipe)" -- or None for a regular file; nothing is opened.  A missing path
    is None (the reader says it is missing)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return None
    return None if stat.S_ISREG(mode) else f"not a regular file: it is {_kind(mode)}"


def read_regular_text(path: str | Path) -> str:
    """The UTF-8 text of the regular file at ``path`` (see :func:`read_regular`).

    Raises UnicodeDecodeError (a ``ValueError``) for bytes that are not UTF-8.
    """
    return read_regular(path).decode("utf-8")


def read_json(path: str | Path):
    """The JSON document of the regular UTF-8 file at ``path`` (see :func:`read_regular`).

    Raises
    ------
    OSError
        As :func:`read_regular`.
    ValueError
        Not UTF-8 (``UnicodeDecodeError``), not JSON (``json.JSONDecodeError``), or nested
        deeper than the parser follows (arrays in arrays thousands deep: a ``RecursionError``
        inside ``json``, said as a ``ValueError``).
    """
    text = read_regular_text(path)
    try:
        return json.loads(text)
    except RecursionError:
        raise ValueError(f"not a usable JSON document: nested more than "
                         f"{sys.getrecursionlimit()} levels deep") from None


def first_existing_parent(path: Path) -> Path:
    """``path`` itself or its nearest ancestor that exists."""
    path = Path(os.path.abspath(path))
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def output_folder_problem(folder: str | Path) -> str | None:
    """Why hilqual could not write into ``folder`` (creating it), or None; writes nothing.

    A folder that exists must be a folder and writable; one that does not must have a
    writable folder as its nearest existing ancestor.
    """
    folder = Path(folder)
    if folder.exists() or folder.is_symlink():
        if not folder.is_dir():
            return "is a file, not a folder" if folder.is_file() else "is not a folder"
        return None if os.access(folder, os.W_OK | os.X_OK) else "is a folder you cannot write"
    ancestor = first_existing_parent(folder)
    if not ancestor.is_dir():
        return f"cannot be created: {ancestor} is a file, not a folder"
    if not os.access(ancestor, os.W_OK | os.X_OK):
        return f"cannot be created: {ancestor} is not writable"
    return None
