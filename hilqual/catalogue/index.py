"""The catalogue's index: each experiment file's id, title and figures, read without validating.

``hilqual list`` shows what the catalogue holds in a fraction of a second: it reads only the
three keys it prints from each ``*.toml`` (tomllib), never the schema, the units, the figures
table or the rig, so nothing heavy is imported.  The full checks are those of
:func:`hilqual.catalogue.loader.load_catalogue` when a run loads the catalogue; this module
refuses only what it cannot list (an unreadable file, a TOML syntax error, a missing or
mistyped id, title or figures, an id used twice), with the same messages (file, id, key).
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from hilqual._toml import loads
from hilqual.errors import CatalogueError
from hilqual.fileio import read_regular

__all__ = ["catalogue_index", "catalogue_files", "read_toml", "fail", "EXAMPLES"]

#: valid entries of the keys read here, shown after a problem
EXAMPLES = {
    "id": 'id = "S1-speed-chirp"',
    "title": 'title = "Speed chirp, 0.03 about 0.1 normalized"',
    "figures": 'figures = ["S1", "S2"]',
}


def fail(problem: str, file, experiment: str | None, key: str | None,
         example: str | None = None) -> CatalogueError:
    """A CatalogueError naming the file, the experiment id and the key, with an example."""
    who = f"experiment {experiment!r}" if experiment else "experiment (no id)"
    text = f"{who}: {problem}"
    if example:
        text += f". Example of a valid entry: {example}"
    return CatalogueError(text, file=str(file), key=key)


def read_toml(path: Path) -> dict:
    """The TOML of one experiment file: a regular UTF-8 file (a FIFO is refused, not read)."""
    try:
        raw = read_regular(path)
    except OSError as exc:
        raise fail(f"cannot read the file: {exc.strerror or exc}", path, None, None) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise fail(f"not UTF-8 text: byte 0x{raw[exc.start]:02x} at line {line} (save the "
                   "file as UTF-8)", path, None, f"line {line}") from None
    try:
        return loads(text)
    except tomllib.TOMLDecodeError as exc:
        match = re.search(r'^[ \t]*id[ \t]*=[ \t]*"([^"\n]*)"', text, re.MULTILINE)
        line = re.search(r"line (\d+)", str(exc))
        key = None
        if line:
            source = text.splitlines()[int(line.group(1)) - 1:int(line.group(1))] or [""]
            key = source[0].split("=")[0].strip().strip("[]") or f"line {line.group(1)}"
        raise fail(f"TOML syntax error: {exc}", path, match.group(1) if match else None,
                   key, 'duration = "12 s"  (strings in double quotes, tables in [brackets])'
                   ) from None


def catalogue_files(directory: Path) -> list[Path]:
    """The experiment files of a catalogue folder (``*.toml``, not recursive), sorted.

    Raises
    ------
    CatalogueError
        No such folder, or no experiment file in it.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise fail("catalogue directory does not exist", directory, None, None)
    files = sorted(directory.glob("*.toml"))
    if not files:
        raise fail("empty catalogue: no *.toml experiment files", directory, None, None,
                   EXAMPLES["id"])
    return files


def _entry(path: Path) -> dict:
    data = read_toml(path)
    exp_id = data.get("id")
    if not isinstance(exp_id, str) or not exp_id:
        raise fail("'id' must be a non-empty string", path, None, "id", EXAMPLES["id"])
    title = data.get("title")
    if not isinstance(title, str) or not title:
        raise fail("'title' must be a non-empty string", path, exp_id, "title",
                   EXAMPLES["title"])
    figures = data.get("figures", [])
    if not isinstance(figures, list) or not all(isinstance(f, str) for f in figures):
        raise fail("'figures' must be a list of figure ids", path, exp_id, "figures",
                   EXAMPLES["figures"])
    return {"id": exp_id, "title": title, "figures": list(figures)}


def catalogue_index(directory: str | Path) -> list[dict]:
    """``[{"id", "title", "figures"}]`` of every experiment file of ``directory``, in file
    name order.

    Raises
    ------
    CatalogueError
        See the module docstring.
    """
    seen: dict[str, Path] = {}
    entries = []
    for path in catalogue_files(Path(directory)):
        entry = _entry(path)
        if entry["id"] in seen:
            raise fail(f"duplicate id: also defined in {seen[entry['id']]}", path,
                       entry["id"], "id")
        seen[entry["id"]] = path
        entries.append(entry)
    return entries
