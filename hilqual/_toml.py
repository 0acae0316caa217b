"""Reading the project's TOML files (rig files, figures, references, sweep specs) in one way.

tomllib (standard library) only: no evaluation, no custom types.  An unreadable file or a
syntax error becomes the caller's :class:`~hilqual.errors.InputError` subclass naming the file.
A text parsed before in the process is not parsed again (:func:`loads`: a run reads its rig file
and the figures several times); each caller gets its own copy.
"""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Any, Callable, Collection, Mapping

from hilqual.errors import InputError

__all__ = ["read_toml", "read_toml_text", "loads", "section_table"]

#: parsed documents by their text (a run's few files; bounded for a long process)
_PARSED: dict[str, dict] = {}
_PARSED_LIMIT = 256


def loads(text: str) -> dict:
    """``tomllib.loads(text)``, a new copy at each call (the caller may change it); raises
    ``tomllib.TOMLDecodeError`` as tomllib does."""
    parsed = _PARSED.get(text)
    if parsed is None:
        parsed = tomllib.loads(text)
        if len(_PARSED) >= _PARSED_LIMIT:
            _PARSED.clear()
        _PARSED[text] = parsed
    return copy.deepcopy(parsed)


def read_toml(path: str | Path, *, what: str, error: type[InputError] = InputError) -> dict:
    """Parse the TOML file at ``path`` (its text: :func:`read_toml_text`).

    Parameters
    ----------
    path : str or Path
    what : str
        What the file is, for messages ("rig file", "reference figures", ...).
    error : InputError subclass
        Raised, naming the file, when the file is missing, unreadable or not valid TOML.
    """
    text = read_toml_text(path, what=what, error=error)
    try:
        return loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"TOML syntax error: {exc}", file=str(path)) from None


def read_toml_text(path: str | Path, *, what: str, error: type[InputError] = InputError) -> str:
    """The text of the TOML file at ``path`` (not parsed); ``error`` naming the file when it
    is missing, unreadable or not UTF-8."""
    from hilqual.fileio import read_regular_text

    path = Path(path)
    try:
        text = read_regular_text(path)  # a FIFO is refused, not waited on
    except FileNotFoundError:
        raise error(f"no such {what} file", file=str(path)) from None
    except UnicodeDecodeError as exc:
        line = exc.object[:exc.start].count(b"\n") + 1
        raise error(f"not UTF-8 text: byte 0x{exc.object[exc.start]:02x} at line {line} (save "
                    "the file as UTF-8)", file=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"cannot read the {what}: {getattr(exc, 'strerror', None) or exc}",
                    file=str(path)) from None
    return text


def section_table(raw: Mapping[str, Any], section: str, keys: Collection[str], file: str, *,
                  error: type[InputError] = InputError,
                  unknown: Callable[[str], str] = lambda dotted: "unknown key") -> Mapping:
    """The ``[section]`` table of a parsed file whose sections must all be present and hold
    only ``keys``.

    Raises ``error`` naming ``file`` and the key: "missing section", or ``unknown(dotted)``
    for a key the section does not have (a did-you-mean, where the caller has one).
    """
    table = raw.get(section)
    if not isinstance(table, Mapping):
        raise error("missing section", file=file, key=section)
    for key in table:
        if key not in keys:
            raise error(unknown(f"{section}.{key}"), file=file, key=f"{section}.{key}")
    return table
