"""``hilqual stimuli export DIR [-k PATTERN]``: command profiles and a manifest for a real rig.

Writes ``<name>.stimulus.csv`` and ``<name>.stimulus.mat`` per experiment (and sweep
point) and ``manifest.json`` (see :mod:`hilqual.adapters.stimuli`); record the runs under
the file names the manifest gives, then ``hilqual run-suite --rig traces:DIR``.
A bad catalogue or rig exits 2 and writes nothing.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from hilqual.paths import DEFAULT_CATALOGUE

    sub = parser.add_subparsers(dest="stimuli_command", required=True,
                                parser_class=type(parser))
    export = sub.add_parser("export", help="write each experiment's command profiles (CSV, "
                            ".mat) and a manifest of what to record",
                            description=__doc__.split("\n\n")[0])
    export.add_argument("directory", type=Path, metavar="DIR", help="folder to write into")
    export.add_argument("-k", dest="pattern", help="only experiments whose id contains or "
                        "glob-matches PATTERN")
    export.add_argument("--catalogue", type=Path, default=DEFAULT_CATALOGUE,
                        help="catalogue folder (default: the bundled experiments/)")
    export.add_argument("--rig", help="rig file whose controller step and motor constants "
                        "the stimuli use (default: each experiment's rig)")


def run(args) -> int:
    from hilqual.adapters.stimuli import export_stimuli
    from hilqual.errors import InputError
    from hilqual.fileio import output_folder_problem

    problem = output_folder_problem(args.directory)
    if problem:
        raise InputError(f"the stimuli folder {problem}", file=str(args.directory), key="DIR")
    manifest = export_stimuli(args.directory, catalogue_dir=args.catalogue,
                              pattern=args.pattern, rig=args.rig)
    entries = json.loads(manifest.read_text(encoding="utf-8"))["experiments"]
    for entry in entries:
        env = " (environment runs on the target)" if entry["environment"] else ""
        print(f"{entry['name']}: {entry['stimulus']['csv']}, {entry['stimulus']['mat']} -> "
              f"record {entry['record']['file']}{env}")
    print(f"{len(entries)} stimuli and {manifest}")
    return 0
