"""A report's plots kept on disk by what they draw: a re-render draws only what changed.

A plot's *fingerprint* is a hash of everything its drawing depends on: the values its
``draw`` closure holds (traces, frequency responses, marks, history rows: numpy arrays and
pandas frames by their bytes, plain values by their repr, nested functions by their code and
closures, an object with a ``__fingerprint__()`` method -- a trace read only when drawn,
:mod:`hilqual.report.lazytrace` -- by what that returns), its key and height, and the
drawing version -- the source of the hilqual package, the matplotlib and numpy versions, the
report's rcParams, resolution and compression.  A
closure holding anything else (an object this module does not know) has no fingerprint and is
always drawn.  The same fingerprint draws the same bytes (matplotlib's Agg and SVG writers are
deterministic with the report's ``svg.hashsalt``), so a cached plot is the plot.

The cache is ``$HILQUAL_CACHE_DIR/report-plots`` (``~/.cache/hilqual`` by default), two files
per plot: ``<fingerprint>.pix`` (the pixels of report.pdf) and ``<fingerprint>.svg`` (for
report.html), each with a digest of its contents, written to a
temporary name and renamed (a concurrent reader sees a whole file or none; a torn file fails
its digest and is drawn again).  The least recently used files go once the folder passes
:data:`MAX_BYTES`.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import os
import sys
import tempfile
import types
from pathlib import Path

import numpy as np

from hilqual._jit_cache import cache_root

__all__ = ["PlotCache", "fingerprint", "drawing_version", "source_digest", "MAX_BYTES"]

#: the cache folder is pruned to three quarters of this [bytes] when it grows past it
MAX_BYTES = 512 * 1024 * 1024
_DIGEST = 16    # bytes of the blake2b digest heading each file
_PACKAGE = Path(__file__).resolve().parents[1]


@functools.lru_cache(maxsize=None)
def source_digest() -> bytes:
    """A digest of the hilqual package's source (every ``.py`` file, by path and bytes)."""
    digest = hashlib.blake2b(digest_size=_DIGEST)
    for path in sorted(_PACKAGE.rglob("*.py")):
        digest.update(str(path.relative_to(_PACKAGE)).encode())
        digest.update(path.read_bytes())
    return digest.digest()


def drawing_version(settings) -> bytes:
    """What every plot's drawing depends on beyond its data: the package source, the library
    versions and ``settings`` (the rcParams, resolution and compression, as a repr-able
    value)."""
    digest = hashlib.blake2b(source_digest(), digest_size=_DIGEST)
    digest.update(f"{_matplotlib_version()}|{np.__version__}|{settings!r}".encode())
    return digest.digest()


@functools.lru_cache(maxsize=None)
def _matplotlib_version() -> str:
    """What the installed matplotlib's ``_version.py`` says (its ``__version__``), read
    without importing matplotlib: a re-render with every plot cached draws nothing."""
    import importlib.util

    spec = importlib.util.find_spec("matplotlib")
    try:
        return Path(spec.origin).with_name("_version.py").read_text(encoding="utf-8")
    except (AttributeError, TypeError, OSError, UnicodeDecodeError):
        import matplotlib

        return matplotlib.__version__


class _Unknown(TypeError):
    """A value the fingerprint cannot stand for (the plot is then not cached)."""


def _feed_array(digest, values: np.ndarray) -> None:
    if values.dtype == object:
        import pandas as pd

        values = pd.util.hash_array(values)   # strings, None: by value, never by address
    digest.update(f"a{values.dtype.str}{values.shape}".encode())
    digest.update(np.ascontiguousarray(values).tobytes())


def _feed_frame(digest, frame) -> None:
    digest.update(f"f{list(map(str, frame.columns))!r}".encode())
    _feed_array(digest, frame.index.to_numpy())
    for column in frame.columns:
        _feed_array(digest, frame[column].to_numpy())


def _feed_function(digest, function, seen) -> None:
    code = function.__code__
    digest.update(f"c{function.__module__}.{code.co_qualname}:{code.co_firstlineno}".encode())
    digest.update(code.co_code)
    for name in ("__defaults__", "__kwdefaults__"):
        _feed(digest, getattr(function, name), seen)
    for cell in function.__closure__ or ():
        _feed(digest, cell.cell_contents, seen)


_PLAIN = (type(None), bool, int, float, complex, str, bytes, np.generic)


def _as_frame(value):
    """``value`` as a pandas DataFrame when it is a frame or a series, else None (when pandas
    was never imported, nothing is either)."""
    pd = sys.modules.get("pandas")
    if pd is None:
        return None
    if isinstance(value, pd.DataFrame):
        return value
    return value.to_frame() if isinstance(value, pd.Series) else None


def _feed(digest, value, seen: set) -> None:
    """Feed ``value`` into ``digest``, or raise _Unknown."""
    if isinstance(value, _PLAIN):
        digest.update(f"{type(value).__name__}:{value!r};".encode())
        return
    if isinstance(value, (types.ModuleType, type)):
        digest.update(f"m{getattr(value, '__qualname__', value.__name__)};".encode())
        return
    if id(value) in seen:
        digest.update(b"@")
        return
    seen.add(id(value))
    if isinstance(value, np.ndarray):
        _feed_array(digest, value)
    elif (frame := _as_frame(value)) is not None:
        _feed_frame(digest, frame)
    elif isinstance(value, (list, tuple)):
        digest.update(f"l{len(value)}".encode())
        for item in value:
            _feed(digest, item, seen)
    elif isinstance(value, dict):
        digest.update(f"d{len(value)}".encode())
        for key, item in value.items():
            _feed(digest, key, seen)
            _feed(digest, item, seen)
    elif isinstance(value, (set, frozenset)):
        digest.update(f"s{sorted(map(repr, value))!r}".encode())
    elif dataclasses.is_dataclass(value):
        digest.update(f"D{type(value).__qualname__}".encode())
        _feed(digest, [getattr(value, f.name) for f in dataclasses.fields(value)], seen)
    elif isinstance(value, types.FunctionType):
        _feed_function(digest, value, seen)
    elif isinstance(value, functools.partial):
        _feed(digest, (value.func, value.args, value.keywords), seen)
    elif callable(getattr(type(value), "__fingerprint__", None)):
        digest.update(f"F{type(value).__qualname__}:{value.__fingerprint__()};".encode())
    else:
        raise _Unknown(type(value).__qualname__)


def fingerprint(plot, version: bytes) -> str | None:
    """The hex fingerprint of ``plot`` (a :class:`~hilqual.report.plots.Plot`) under the
    drawing ``version``, or None when its closure holds a value this module cannot hash."""
    digest = hashlib.blake2b(version, digest_size=20)
    try:
        _feed(digest, (plot.key, float(plot.height_in), plot.draw), set())
    except (_Unknown, TypeError, ValueError, RecursionError):
        return None
    return digest.hexdigest()


def _write(path: Path, payload: bytes) -> None:
    """``path`` = digest + payload, through a temporary name (no fsync: a cache)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(hashlib.blake2b(payload, digest_size=_DIGEST).digest())
            handle.write(payload)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _read(path: Path) -> bytes | None:
    try:
        data = path.read_bytes()
    except OSError:
        return None
    payload = data[_DIGEST:]
    if hashlib.blake2b(payload, digest_size=_DIGEST).digest() != data[:_DIGEST]:
        return None
    try:
        os.utime(path)   # recently used: pruned last
    except OSError:
        pass
    return payload


class PlotCache:
    """The plots' pixels and SVGs by fingerprint in ``folder`` (default: the cache root's
    ``report-plots``).  Every method swallows the file system's refusals: a cache that cannot
    be read or written is a cache that misses."""

    def __init__(self, folder: str | Path | None = None):
        self.folder = Path(folder) if folder is not None else cache_root() / "report-plots"

    def get(self, key: str | None, kind: str) -> bytes | None:
        """The cached ``kind`` (``"pix"``, ``"svg"``) of fingerprint ``key``, or None."""
        return _read(self.folder / f"{key}.{kind}") if key else None

    def put(self, key: str | None, kind: str, payload: bytes) -> None:
        """Keep ``payload`` as the ``kind`` of fingerprint ``key`` (nothing when key is None)."""
        if not key:
            return
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            _write(self.folder / f"{key}.{kind}", payload)
        except OSError:
            pass

    def prune(self, max_bytes: int = MAX_BYTES) -> None:
        """Remove the least recently used files until the folder holds at most three
        quarters of ``max_bytes`` (nothing when it holds less than ``max_bytes``)."""
        entries = []
        try:
            with os.scandir(self.folder) as listing:
                for entry in listing:
                    try:
                        if entry.is_file():
                            info = entry.stat()
                            entries.append((info.st_mtime, info.st_size, entry.path))
                    except OSError:  # renamed or removed meanwhile by another process
                        continue
        except OSError:
            return
        total = sum(size for _, size, _ in entries)
        if total <= max_bytes:
            return
        for _, size, path in sorted(entries):
            if total <= 0.75 * max_bytes:
                break
            try:
                os.unlink(path)
                total -= size
            except OSError:
                pass
