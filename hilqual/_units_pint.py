"""pint's registry for :mod:`hilqual.units`, built on first use, and the answers of its
parser remembered on disk between processes.

Building pint's registry costs a process about half a second (importing pint, which imports
dask when it is installed, and loading its definitions), while a run parses the same few
hundred texts of the rig file and the catalogue every time.  Each answer -- a text's value in
SI or the problem with it, a conversion factor -- is a float or a string that pint computed;
it is kept in a JSON file (floats are written as their shortest repr, read back to the bit)
under the cache folder, so a process whose texts were all seen before never imports pint.

The file's name is a hash of hilqual's unit code (``units.py`` and this module) and of the
installed pint (its folder, and the size and time of its definition files): an edit or an
upgrade starts a new file.  A file that cannot be read is ignored; one that cannot be written
(a read-only home) is not written.  New answers are written when the process ends (also a
pool's worker process), at most :data:`LIMIT` of them, the newest kept.
"""

from __future__ import annotations

import atexit
import functools
import hashlib
import importlib.util
import json
import os
import pickle
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hilqual._jit_cache import cache_root
from hilqual.fileio import write_atomic

if TYPE_CHECKING:
    import pint

__all__ = ["registry", "remembered", "magnitude_as", "lookup", "missing", "remember", "save",
           "memo_path", "LIMIT"]

#: most answers kept in the file (a sweep parses a new text for every sampled value)
LIMIT = 20000
_MISSING = object()
_state: dict = {"digest": None, "path": None, "tables": None, "dirty": False, "hooked": False}


def _forked() -> None:  # a forked worker keeps its own answers and saves them when it ends
    _state.update(dirty=False, hooked=False)


os.register_at_fork(after_in_child=_forked)


def _pint_stamp() -> str:
    """Where pint is installed and the size and time of its files that define units."""
    spec = importlib.util.find_spec("pint")
    if spec is None or spec.origin is None:
        return "no pint"
    folder = Path(spec.origin).parent
    parts = [str(folder), sys.version, np.__version__]
    for name in ("__init__.py", "default_en.txt", "constants_en.txt"):
        try:
            stat = (folder / name).stat()
            parts.append(f"{name}:{stat.st_size}:{stat.st_mtime_ns}")
        except OSError:
            parts.append(f"{name}:-")
    return "|".join(parts)


def memo_path() -> Path:
    """The memo file of this hilqual and this pint (and Python and numpy) in the cache folder."""
    if _state["digest"] is None:
        digest = hashlib.sha256(_pint_stamp().encode())
        here = Path(__file__).resolve().parent
        for name in ("units.py", "_units_pint.py"):
            digest.update((here / name).read_bytes())
        _state["digest"] = digest.hexdigest()[:16]
    return cache_root() / f"units-{_state['digest']}.json"


def _tables() -> dict:
    if _state["tables"] is None or _state["path"] != memo_path():
        _state["path"] = memo_path()
        try:
            tables = json.loads(memo_path().read_text(encoding="utf-8"))
            if not isinstance(tables, dict) or not all(isinstance(t, dict)
                                                       for t in tables.values()):
                tables = {}
        except (OSError, ValueError):
            tables = {}
        _state["tables"] = tables
    return _state["tables"]


def lookup(table: str, key: str):
    """The remembered answer, or :data:`_MISSING` (compare with ``is``)."""
    return _tables().get(table, {}).get(key, _MISSING)


def remember(table: str, key: str, value) -> None:
    """Keep ``value`` (JSON: floats, strings, None, lists of them) for the end of the process."""
    _tables().setdefault(table, {})[key] = value
    _state["dirty"] = True
    if not _state["hooked"]:
        _state["hooked"] = True
        atexit.register(save)
        from multiprocessing import util  # a pool's worker ends without atexit

        util.Finalize(None, save, exitpriority=0)


def save() -> None:
    """Write the new answers (merged with the file's, which a concurrent process may have
    grown); quietly nothing when the folder cannot be written."""
    if not _state["dirty"]:
        return
    _state["dirty"] = False
    mine = _state["tables"] or {}
    _state["tables"] = None
    merged = _tables()
    for table, answers in mine.items():
        merged.setdefault(table, {}).update(answers)
    count = sum(len(answers) for answers in merged.values())
    for answers in merged.values():
        for key in list(answers)[:max(0, count - LIMIT)]:
            del answers[key]
            count -= 1
    try:
        write_atomic(memo_path(), json.dumps(merged, separators=(",", ":")))
    except OSError:
        pass


def missing(value) -> bool:
    """Whether ``value`` is :func:`lookup`'s answer for an unknown key."""
    return value is _MISSING


def remembered(table: str, key: str, answer_of):
    """``answer_of()`` (a tuple of JSON values), or its answer remembered on disk."""
    answer = lookup(table, key)
    if missing(answer):
        answer = answer_of()
        remember(table, key, list(answer))
    return tuple(answer)


def _new_registry() -> pint.UnitRegistry:
    """A new registry, its parsed definitions read from hilqual's cache when there (a fifth
    of the time of parsing pint's definition files).  The folder is per pint version; a cache
    that cannot be read or written (a half-written file of a concurrent first run, a
    read-only home) is left aside and the definitions are parsed."""
    import pint

    folder = cache_root() / f"pint-{pint.__version__}"
    try:
        return pint.UnitRegistry(cache_folder=folder)
    except (OSError, EOFError, ValueError, AttributeError, ImportError, pickle.PickleError):
        return pint.UnitRegistry(cache_folder=None)


@functools.cache
def registry() -> pint.UnitRegistry:
    """The package's unit registry (not pint's application registry), built on first use."""
    ureg = _new_registry()
    ureg.define("normalized = 3000 * revolution / minute = _ = normalized_speed = unit_speed")
    ureg.define("gpm = gallon / minute = GPM")
    ureg.define("@alias revolution = rev")
    return ureg


@functools.lru_cache(maxsize=1024)
def magnitude_as(text: str, unit: str) -> float:
    """``ureg.Quantity(text).m_as(unit)``: a quantity text already checked to have the
    dimension of ``unit`` (pint's expression parser), remembered on disk."""
    return remembered("magnitude", f"{text!r}|{unit}",
                      lambda: (float(registry().Quantity(text).m_as(unit)),))[0]
