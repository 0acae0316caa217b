"""Read and write results.json: :func:`load_results` (schema 3, or 2 upgraded) and
:func:`write_results` (atomically: a temporary file fsynced and renamed into place)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from hilqual.errors import InputError
from hilqual.fileio import read_json, write_atomic
from hilqual.results.model import SCHEMA, Results
from hilqual.results.upgrade import upgrade

__all__ = ["load_results", "results_from_document", "write_results", "READABLE_SCHEMAS"]

#: the schemas :func:`load_results` reads (2 is upgraded)
READABLE_SCHEMAS = (2, 3)


def _key(location: tuple) -> str:
    out = ""
    for part in location:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def results_from_document(document: Any, file: str | Path | None = None) -> Results:
    """The typed results of a parsed results.json (schema 3, or 2 upgraded).

    Raises
    ------
    InputError
        Not an object, a schema other than 2 or 3, or a key missing, of the wrong type or
        unknown: the message names the file and the key.
    """
    where = None if file is None else str(file)
    if not isinstance(document, dict):
        raise InputError("results.json must hold a JSON object", file=where)
    schema = document.get("schema")
    if schema not in READABLE_SCHEMAS:
        raise InputError(f"results.json of schema {schema!r}: hilqual reads schema 3 and 2 "
                         "(an older run folder: run the suite again)", file=where, key="schema")
    if schema == 2:
        document = upgrade(document)
    try:
        return Results.model_validate(document)
    except ValidationError as exc:
        first = exc.errors()[0]
        key = _key(first["loc"])
        raise InputError(f"{first['msg']} (results.json schema {schema})", file=where,
                         key=key or None) from None


def load_results(path: str | Path) -> Results:
    """The results of ``path`` (a results.json, or a run folder holding one).

    Raises
    ------
    InputError
        No such file, not a regular file, not UTF-8 JSON, or not a results.json this reader
        knows (:func:`results_from_document`): exit 2.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "results.json"
    try:
        document = read_json(path)
    except FileNotFoundError:
        raise InputError("no results.json: not a run folder", file=str(path)) from None
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read results.json: {exc}", file=str(path)) from None
    return results_from_document(document, path)


def write_results(results: Results, run_dir: Path, *, no_links: bool = False) -> Path:
    """``run_dir/results.json`` (schema 3), written atomically."""
    assert results.schema_ == SCHEMA
    path = Path(run_dir) / "results.json"
    write_atomic(path, json.dumps(results.document(), indent=2, ensure_ascii=False) + "\n",
                 no_links=no_links)
    return path
