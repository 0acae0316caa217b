"""``hilqual envelope SPEC``: the envelope map -- which rig can emulate which environment.

Runs the spec's grid (virtual mass by natural frequency x mean valve flow) on each of its
rigs, writes ``summary.json`` and ``envelope.html`` into ``--out`` (default
``reports/envelope/<spec name>/``) and prints the wall time as a benchmark line
(``envelope_wall_s: ...``).  Exit 0 when written; 2 on a bad spec, rig or point (nothing
run, nothing written).  The map's verdicts are findings, not a gate.
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from hilqual.cli.options import add_executor_arguments
    from hilqual.cli.run_suite import add_verbosity

    parser.add_argument("spec", type=Path, help="envelope spec TOML "
                        "(experiments/envelope/cylinder-envelope.toml)")
    parser.add_argument("--out", type=Path, default=None,
                        help="folder for summary.json and envelope.html "
                             "(default reports/envelope/<spec name>/)")
    add_executor_arguments(parser)
    add_verbosity(parser, quiet="no progress on stderr (the summary is still printed)",
                  verbose="a progress line per run also when stderr is not a terminal")


def run(args) -> int:
    import time

    from hilqual.cli.options import check_executor_arguments
    from hilqual.cli.progress import Progress, time_left
    from hilqual.cli.run_suite import verbosity_of
    from hilqual.envelope import load_envelope_spec
    from hilqual.envelope.report import render_envelope_html
    from hilqual.envelope.run import RULES, run_envelope
    from hilqual.interrupts import terminate_as_interrupt

    check_executor_arguments(args)
    spec = load_envelope_spec(args.spec)
    out = args.out or Path("reports") / "envelope" / args.spec.stem
    start = time.monotonic()
    progress = Progress("envelope", lambda done, total: " ".join(
        [f"{done}/{total} runs", time_left(start, done, total)]).rstrip(),
        verbosity_of(args), finished=lambda done, total: done == total)
    with terminate_as_interrupt():
        summary = run_envelope(spec, out, jobs=args.jobs, scheduler=args.scheduler,
                               progress=progress)
    progress.end()
    page = render_envelope_html(out, summary)
    print(f"envelope {spec.title}: {summary['runs']} runs on {summary['executor']}")
    for rule, label in RULES.items():
        counts = ", ".join(f"{k} {n}" for k, n in summary["counts"][rule].items())
        print(f"  better choice, {label}: {counts}")
    print(f"  results: {out / 'summary.json'}, {page}")
    print(f"envelope_wall_s: {summary['wall_s']:.1f}")
    return 0
