"""``hilqual approve RUN_DIR [--check]``: approve a full run's verdicts, or check a run against them.

``approve RUN_DIR`` writes ``reference_data/approved/<rig>.json`` (review its diff in the
commit) and marks the run approved in the history, so it can be the regression baseline.
``approve RUN_DIR --check`` exits 1 when the run's verdicts differ from the approved ones in
either direction or a metric regressed against them; 0 when they match (the project's CI).
"""

from __future__ import annotations

import json
from pathlib import Path


__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    parser.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a run folder (results.json)")
    parser.add_argument("--check", action="store_true",
                        help="compare the run with the approved verdicts instead of approving it")
    parser.add_argument("--approved", type=Path, default=None, metavar="DIR",
                        help="folder of the approved files (default reference_data/approved)")
    parser.add_argument("--history", type=Path, default=Path("reports") / "history.sqlite",
                        help="history in which to mark the run approved")


def run(args) -> int:
    from hilqual import store
    from hilqual.suite.approve import (approved_path, compare_with_approved, read_run,
                                       write_approved)

    document = read_run(args.run_dir)
    if args.check:
        path, approved, problems = compare_with_approved(document, args.approved)
        for problem in problems:
            print(problem)
        verdict = "MATCH" if not problems else f"DIFFERENT ({len(problems)})"
        print(f"approved verdicts {path}: {verdict} (run {document['run_id']}, approved run "
              f"{approved['run_id']})")
        return 0 if not problems else 1
    path = approved_path(document["rig"]["name"], args.approved)
    written, changed = write_approved(document, path)
    for line in changed:
        print(f"changed {line}")
    marked = store.mark_approved(args.history, document["run_id"]) if args.history else False
    print(f"approved {len(json.loads(written.read_text())['verdicts'])} verdicts of run "
          f"{document['run_id']} into {written}"
          + (f"; marked approved in {args.history}" if marked else ""))
    return 0
