"""``hilqual history [--experiment ID] [--metric NAME]``: metric values run by run."""

from __future__ import annotations

import json
from pathlib import Path


__all__ = ["add_arguments", "run"]

DEFAULT_HISTORY = Path("reports") / "history.sqlite"


def add_arguments(parser) -> None:
    parser.add_argument("--experiment", help="only experiments whose id contains or "
                        "glob-matches this (as -k)")
    parser.add_argument("--metric", help="only metrics whose name contains or glob-matches this")
    parser.add_argument("--history", type=Path, default=None,
                        help=f"history database (default {DEFAULT_HISTORY})")
    parser.add_argument("--json", action="store_true", help="rows as a JSON list")


def _history_file(given: Path | None) -> Path:
    """The history to read: ``--history`` must be an undamaged history file; the default may
    be missing (no run recorded yet)."""
    from hilqual.errors import InputError
    from hilqual.store import SCHEMA_VERSION, database_problem

    path = given or DEFAULT_HISTORY
    if given is not None and not path.exists():
        raise InputError("no such file: no history there (run-suite records into "
                         f"{DEFAULT_HISTORY} unless given --history)", file=str(path),
                         key="--history")
    if path.exists() and path.is_dir():
        raise InputError("is a folder, not a history database", file=str(path),
                         key="--history")
    if path.exists():
        database_problem(path, schema_version=SCHEMA_VERSION)
    return path


def run(args) -> int:
    from hilqual.store import metric_history

    args.history = _history_file(args.history)
    rows = metric_history(args.history, args.experiment, args.metric)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    if not rows:
        print(_nothing_matches(args))
        return 0
    for r in rows:
        value = "nan" if r["value"] is None else f"{r['value']:.6g}"
        point = "" if r["point"] == 0 else f"[{r['point']}]"
        print(f"{r['started_at']}  {r['run_id']}  {r['gate']:<4}  {r['experiment']}{point}  "
              f"seed {r['seed']}  {r['metric']} = {value} {r['unit']}")
    return 0


def _nothing_matches(args) -> str:
    """Why there is nothing to show: no runs, or no experiment or metric of that name (with a
    "did you mean" from the names the history holds)."""
    from hilqual.errors import did_you_mean
    from hilqual.store import metric_history

    every = metric_history(args.history) if (args.metric or args.experiment) else []
    if not every:
        return f"no runs recorded in {args.history}"
    parts = []
    for option, value, field in (("--experiment", args.experiment, "experiment"),
                                 ("--metric", args.metric, "metric")):
        names = sorted({r[field] for r in every})
        if value and not any(value in n for n in names):
            hint = did_you_mean(value, names, n=3, cutoff=0.5)
            hint = f" ({hint})" if hint else ""
            parts.append(f"no {field} matches {option} {value!r}{hint}; "
                         f"{len(names)} {field}s in {args.history}")
    return "; ".join(parts) or f"no rows match those options in {args.history}"
