"""``hilqual analyze TRACE --input COL --output COL --kind step|chirp|oscillation``.

The metrics of :mod:`hilqual.metrics.by_kind` on a recorded trace (Parquet, CSV or MATLAB ``.mat``): a
table, or ``--json`` ``{"metrics": {name: {"value", "unit"}}}``.  ``--window START,END``
(seconds) measures only that part of the record: one step of a 500 → 300 → 500 psi record.
Exit 0 when a metric has a value, 1 when every metric is NaN (each with its reason: nothing
was measured), 2 for an input error.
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
    parser.add_argument("--window", default=None, metavar="START,END",
                        help="measure only this part of the record [s], e.g. 2,4 or "
                             "'2 s,4 s' (one step of several); default the whole record")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _seconds(text: str) -> float:
    from hilqual.units import parse_quantity

    try:
        return float(text)
    except ValueError:
        return parse_quantity(text, "s", key="--window")


def _window(text: str | None, t):
    """The samples of ``t`` inside ``--window START,END`` (a boolean mask), or None."""
    from hilqual.errors import InputError

    if text is None:
        return None
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2:
        raise InputError(f"takes START,END in seconds, got {text!r}", key="--window")
    start, end = (_seconds(p) for p in parts)
    inside = (t >= start) & (t <= end)
    if not start < end or inside.sum() < 3:
        raise InputError(f"{start:g} … {end:g} s holds {int(inside.sum())} samples of the record "
                         f"({t[0]:g} … {t[-1]:g} s): give a window inside it", key="--window")
    return inside


def run(args: argparse.Namespace) -> int:
    """Run ``hilqual analyze``; returns the exit code (module doc)."""
    import json
    import sys

    from hilqual.metrics.by_kind import analyze_trace, format_table, metrics_document
    from hilqual.errors import InputError, TraceError
    from hilqual.traceio import read_trace

    if not 0.0 < args.band < 1.0:
        raise InputError(f"must be a fraction in (0, 1), got {args.band}", key="--band")
    frame = read_trace(args.trace, time=args.time, columns=[args.input, args.output])
    t = frame[args.time].to_numpy(dtype=float)
    u = frame[args.input].to_numpy(dtype=float)
    y = frame[args.output].to_numpy(dtype=float)
    inside = _window(args.window, t)
    if inside is not None:
        t, u, y = t[inside], u[inside], y[inside]
    try:
        result = analyze_trace(t, u, y, kind=args.kind, band=args.band, t_step=args.t_step,
                               input_name=args.input, output_name=args.output)
    except TraceError as exc:
        raise TraceError(exc.problem, file=args.trace, key=exc.key) from None
    document = metrics_document(result)
    print(json.dumps(document, indent=2) if args.json else format_table(document))
    if all(entry["value"] is None for entry in document["metrics"].values()):
        print(f"hilqual: every metric of {args.trace} is NaN (the reasons are above): nothing "
              "was measured", file=sys.stderr)
        return 1
    return 0
