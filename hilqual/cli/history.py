"""``hilqual history [--experiment ID] [--metric NAME]``: metric values run by run."""

from __future__ import annotations

import json
from pathlib import Path


__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    parser.add_argument("--experiment", help="only experiments whose id contains or "
                        "glob-matches this (as -k)")
    parser.add_argument("--metric", help="only metrics whose name contains or glob-matches this")
    parser.add_argument("--history", type=Path, default=Path("reports") / "history.sqlite")
    parser.add_argument("--json", action="store_true", help="rows as a JSON list")


def run(args) -> int:
    from hilqual.store import metric_history

    rows = metric_history(args.history, args.experiment, args.metric)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    if not rows:
        print(f"no runs recorded in {args.history}")
        return 0
    for r in rows:
        value = "nan" if r["value"] is None else f"{r['value']:.6g}"
        point = "" if r["point"] == 0 else f"[{r['point']}]"
        print(f"{r['started_at']}  {r['run_id']}  {r['gate']:<4}  {r['experiment']}{point}  "
              f"seed {r['seed']}  {r['metric']} = {value} {r['unit']}")
    return 0
