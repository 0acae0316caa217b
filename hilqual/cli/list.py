"""``hilqual list [--json]``: the experiments of the catalogue (id, title, figures).

Reads only those three keys of each file (:mod:`hilqual.catalogue.index`): listing never
imports the schema, the units or the rig, so it answers at once.  A run validates the rest.
"""

from __future__ import annotations

import json
from pathlib import Path

from hilqual.paths import DEFAULT_CATALOGUE

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    parser.add_argument("--json", action="store_true", help='[{"id", "title", "figures"}]')
    parser.add_argument("--catalogue", type=Path, default=DEFAULT_CATALOGUE)


def run(args) -> int:
    from hilqual.catalogue.index import catalogue_index

    entries = catalogue_index(args.catalogue)
    if args.json:
        print(json.dumps(entries, indent=2, ensure_ascii=False))
        return 0
    width = max(len(e["id"]) for e in entries)
    for e in entries:
        print(f"{e['id'].ljust(width)}  {','.join(e['figures']):<14}  {e['title']}")
    return 0
