"""pint's registry for :mod:`hilqual.units`, built on first use, and the answers of its
parser remembered on disk between processes.

Building pint's registry costs a process about half a second (importing pint, which imports
dask when it is installed, and loading its definitions), while a run parses the same few
hundred texts of the rig file and the catalogue every time.  Each answer -- a text's value in
SI or the problem with it, a conversion factor -- is a float or a string that pint computed;
it is kept in a JSON file (floats are written as their shortest repr, read back to the bit)
under the cache folder, so a process whose texts were all seen before never imports pint.

pint's answer to a text can depend, in its last bit, on what the registry was asked before
(it caches the factor of a compound unit under a key that ``lbf*in*s^2`` and ``in*lbf*s^2``
share, computed in the order of whichever came first).  An answer is therefore remembered
under the whole sequence of questions that led to it (a hash chain), not under its text
alone: a process gets a remembered answer only where a process without the memo would have
asked pint the very same questions before, so its numbers are those pint gives that process,
to the bit.  At the first question the memo cannot answer, the registry is built as
:mod:`hilqual.units` builds it (:func:`set_warm_up`) and asked again the questions answered so
far, in their order, before it answers; from then on pint answers (and the memo learns).

The file's name is a hash of hilqual's unit code (``units.py``, ``_quantities.py`` and this
module), of Python, numpy and the installed pint (its folder, and the size and time of its
definition files): an edit or an upgrade starts a new file. A file that cannot be read is
ignored; one that cannot be written (a read-only home) is not written. New answers are
written when the process ends (also a pool's worker process), at most :data:`LIMIT` of them,
the newest kept. A question about a value asked under :func:`unremembered` (a sweep's
sampled value, which no later process asks again) makes the sequence one no later process
repeats: neither its answer nor any after it is kept, so they do not push out those the next
run asks.
"""

from __future__ import annotations

import atexit
import hashlib
import importlib.util
import json
import os
import pickle
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import numpy as np

from hilqual._jit_cache import cache_root
from hilqual.fileio import write_atomic

if TYPE_CHECKING:
    import pint

__all__ = ["registry", "answer", "LEAVES", "set_warm_up", "magnitude_as", "save", "memo_path",
           "LIMIT", "unremembered", "PER_VALUE"]

#: most answers kept in the file (a sweep asks new questions for every sampled value)
LIMIT = 10000
_state: dict = {"digest": None, "path": None, "tables": None, "dirty": False, "hooked": False,
                "chain": "", "asked": [], "registry": None, "warm_up": None, "learn": True,
                "unique": False}
#: question kinds about one value (a text), not about a unit: under :func:`unremembered` they
#: make the sequence of questions this process's own
PER_VALUE: set[str] = {"magnitude"}
#: question kind -> the function that asks pint (its arguments: those given to :func:`answer`)
LEAVES: dict[str, Callable[..., tuple]] = {}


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
        for name in ("units.py", "_quantities.py", "_units_pint.py"):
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


@contextmanager
def unremembered():
    """While this is open, a question about a value (:data:`PER_VALUE`) makes the sequence of
    questions one no later process repeats: from then on this process keeps no new answer
    for the memo file (they are still pint's, and the questions still lead the chain).
    Questions about units asked meanwhile before any such one are kept as ever.  A process
    forked meanwhile -- a pool's worker -- keeps to it."""
    was = _state["learn"]
    _state["learn"] = False
    try:
        yield
    finally:
        _state["learn"] = was


def _remember(chain: str, value: tuple) -> None:
    if _state["unique"]:
        return
    _tables().setdefault("chain", {})[chain] = list(value)
    _state["dirty"] = True
    if not _state["hooked"]:
        _state["hooked"] = True
        atexit.register(save)
        from multiprocessing import util  # a pool's worker ends without atexit

        util.Finalize(None, save, exitpriority=0)


def answer(kind: str, key: str, args: tuple) -> tuple:
    """``LEAVES[kind](*args)``, pint's answer (a tuple of JSON values) to a question written
    ``key`` -- or the answer remembered for the same questions in the same order."""
    chain = hashlib.sha1(f"{_state['chain']}\x00{kind}\x00{key}".encode()).hexdigest()[:20]
    if not _state["learn"] and kind in PER_VALUE:
        _state["unique"] = True
    if _state["registry"] is None:
        found = _tables().get("chain", {}).get(chain)
        if found is not None:
            _state["chain"] = chain
            _state["asked"].append((kind, args))
            return tuple(found)
        registry()
    value = LEAVES[kind](*args)
    _state["chain"] = chain
    _remember(chain, value)
    return value


def save() -> None:
    """Write the new answers (merged with the file's, which a concurrent process may have
    grown); quietly nothing when the folder cannot be written."""
    if not _state["dirty"]:
        return
    _state["dirty"] = False
    mine = _state["tables"] or {}
    _state["tables"] = None
    _state["path"] = None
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


def set_warm_up(warm_up: Callable[[], object]) -> None:
    """What :func:`registry` asks a new registry first (:mod:`hilqual.units`' examples)."""
    _state["warm_up"] = warm_up


def registry() -> pint.UnitRegistry:
    """The package's unit registry (not pint's application registry), built on first use;
    the questions the memo answered before are asked it again, in their order."""
    if _state["registry"] is None:
        ureg = _new_registry()
        ureg.define("normalized = 3000 * revolution / minute = _ = normalized_speed = unit_speed")
        ureg.define("gpm = gallon / minute = GPM")
        ureg.define("@alias revolution = rev")
        _state["registry"] = ureg
        if _state["warm_up"] is not None:
            _state["warm_up"]()
        asked, _state["asked"] = _state["asked"], []
        for kind, args in asked:
            LEAVES[kind](*args)
    return _state["registry"]


def magnitude_as(text: str, unit: str) -> float:
    """``ureg.Quantity(text).m_as(unit)``: a quantity text already checked to have the
    dimension of ``unit`` (pint's expression parser)."""
    return answer("magnitude", f"{text!r}|{unit}", (text, unit))[0]


def _magnitude(text: str, unit: str) -> tuple:
    value = registry().Quantity(text).m_as(unit)
    return (value if isinstance(value, (int, float)) else float(value),)


LEAVES["magnitude"] = _magnitude
