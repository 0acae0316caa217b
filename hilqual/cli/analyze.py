"""``hilqual analyze TRACE --input COL --output COL --kind step|chirp|oscillation``.

The metrics of :mod:`hilqual.analyze` on a recorded trace (Parquet, CSV or MATLAB ``.mat``): a
table, or ``--json`` ``{"metrics": {name: {"value", "unit"}}}``.
"""

from __future__ import annotations

import argparse

__all__ = ["add_arguments", "run"]

from hilqual.columns import TIME_COLUMN


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``analyze`` options to ``parser``."""
    parser.add_argument("trace", help="trace file (.parquet, .csv or .mat)")
    parser.add_argument("--input", required=True, metavar="COL", help="input (command) column")
    parser.add_argument("--output", required=True, metavar="COL", help="output (response) column")
    parser.add_argument("--kind", required=True, metavar="step|chirp|oscillation",
                        help="what the trace holds")
    parser.add_argument("--band", type=float, default=0.02, metavar="FRACTION",
                        help="settling band as a fraction of the step (default 0.02)")
    parser.add_argument("--t-step", type=float, default=None, metavar="SECONDS",
                        help="step (or oscillation start) time; default from the input")
    parser.add_argument("--time", default=TIME_COLUMN, metavar="COL",
                        help=f"time column [s] (default {TIME_COLUMN})")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def run(args: argparse.Namespace) -> int:
    """Run ``hilqual analyze``; returns the exit code (0)."""
    import json

    from hilqual.analyze import analyze_trace, format_table, metrics_document
    from hilqual.errors import InputError, TraceError
    from hilqual.traceio import read_trace

    if not 0.0 < args.band < 1.0:
        raise InputError(f"must be a fraction in (0, 1), got {args.band}", key="--band")
    frame = read_trace(args.trace, time=args.time, columns=[args.input, args.output])
    t = frame[args.time].to_numpy(dtype=float)
    u = frame[args.input].to_numpy(dtype=float)
    y = frame[args.output].to_numpy(dtype=float)
    try:
        result = analyze_trace(t, u, y, kind=args.kind, band=args.band, t_step=args.t_step,
                               input_name=args.input, output_name=args.output)
    except TraceError as exc:
        raise TraceError(exc.problem, file=args.trace, key=exc.key) from None
    document = metrics_document(result)
    print(json.dumps(document, indent=2) if args.json else format_table(document))
    return 0
