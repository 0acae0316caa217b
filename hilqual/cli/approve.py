"""``hilqual approve RUN_DIR [--check]``: approve a full run's verdicts and traces, or check a run
against them.

``approve RUN_DIR`` lists what it is about to accept -- each verdict that changes, each trace
signal that left its tube or moved inside it, each new or dropped trace baseline -- then writes
``reference_data/approved/<rig>.json`` and the approved traces ``<rig>/<name>.parquet``
(:mod:`hilqual.baselines.approved`; review the diff in the commit) and marks the run approved
in the history, so it can be the regression baseline.  ``approve RUN_DIR --check`` exits 1
when the run's verdicts differ from the approved ones in either direction, a metric regressed
against them or a trace left its tube; 0 when they match (the project's CI).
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


def _check(results, document: dict, args, folder: Path) -> int:
    from hilqual.baselines.document import regression_line, trace_regressions
    from hilqual.suite.approve import compare_with_approved

    path, approved, problems = compare_with_approved(results, args.approved)
    _, left = trace_regressions(document, args.run_dir, folder)
    problems += [f"trace left its tube: {r['experiment']} {regression_line(r)}" for r in left]
    for problem in problems:
        print(problem)
    verdict = "MATCH" if not problems else f"DIFFERENT ({len(problems)})"
    print(f"approved verdicts {path} and traces {folder}: {verdict} (run {document['run_id']}, "
          f"approved run {approved['run_id']})")
    return 0 if not problems else 1


def _accepting(document: dict, run_dir: Path, folder: Path) -> list[str]:
    """What approving the run changes in the trace baselines, one line each."""
    from hilqual.baselines.approved import run_traces
    from hilqual.baselines.document import trace_regressions

    entries, _ = trace_regressions(document, run_dir, folder)
    lines = []
    for exp_id, found in entries.items():
        for e in found:
            if e["status"] == "fail" or (e["status"] == "pass" and not e.get("identical")):
                lines.append(f"accepting trace {exp_id} {e['trace']} {e['signal']}: {e['reason']}")
            elif e["status"] == "not compared" and not Path(e["reference"] or "").is_file():
                lines.append(f"new trace baseline {exp_id} {e['trace']} {e['signal']}")
            elif e["status"] == "not compared":
                lines.append(f"renewing trace baseline {exp_id} {e['trace']} {e['signal']}: "
                             f"{e['reason']}")
    names = {name for _, name, _, _ in run_traces(document, run_dir)}
    stale = sorted(p.stem for p in folder.glob("*.parquet")) if folder.is_dir() else []
    return lines + [f"dropping trace baseline {name} (not in this run)" for name in stale
                    if name not in names]


def run(args) -> int:
    from hilqual import store
    from hilqual.baselines.approved import approved_traces_dir, write_approved_traces
    from hilqual.results import schema2
    from hilqual.suite.approve import approved_document, approved_path, read_run, write_approved

    results = read_run(args.run_dir)
    document = schema2(results)  # the trace baselines walk the schema-2 shape
    path = approved_path(results.rig.name, args.approved)
    folder = approved_traces_dir(results.rig.name, args.approved)
    if args.check:
        return _check(results, document, args, folder)
    approved_document(results)  # a partial or --set run is refused before anything is written
    for line in _accepting(document, args.run_dir, folder):
        print(line)
    traces = write_approved_traces(document, args.run_dir, folder)
    written, changed = write_approved(results, path, traces)
    for line in changed:
        print(f"changed {line}")
    marked = store.mark_approved(args.history, document["run_id"]) if args.history else False
    print(f"approved {len(json.loads(written.read_text())['verdicts'])} verdicts and {len(traces)} "
          f"traces of run {document['run_id']} into {written} and {folder}"
          + (f"; marked approved in {args.history}" if marked else ""))
    return 0
