"""``hilqual report RUN_DIR``: re-render report.html and report.pdf from a run folder.

Reads ``results.json``, the traces and the files the run wrote; nothing is simulated.  Each
stage (reading, drawing the plots and laying out the PDF, writing the page) is said on stderr
as it begins, with the time the whole took the last time here (``-q``: only the paths).  A sweep folder
(``summary.json``, no ``results.json``) gets its ``sweep.html`` re-rendered instead.  Exit 0
when the reports were written, 1 when report.pdf could not be written (WeasyPrint or its
system libraries missing; report.html is written), 2 when the folder or its results cannot
be used.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hilqual.cli.options import say_font_note
from hilqual.cli.run_suite import add_verbosity, verbosity_of


__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``report`` options to ``parser``."""
    parser.add_argument("run_dir", metavar="RUN_DIR",
                        help="a run folder with results.json, or a sweep folder with summary.json")
    parser.add_argument("--no-pdf", action="store_true", help="write report.html only")
    parser.add_argument("--no-html", action="store_true", help="write report.pdf only")
    add_verbosity(parser, quiet="print only the paths written (and errors)",
                  verbose="the same stages (they are printed by default)")


def _experiments(folder: Path) -> int | str:
    """How many experiments the run folder's results.json holds ("?" when it cannot say:
    the report then says why)."""
    from hilqual.fileio import read_json

    try:
        return len(read_json(folder / "results.json")["experiments"])
    except Exception:  # noqa: BLE001 - only an estimate; build_reports names the problem
        return "?"


def run(args: argparse.Namespace) -> int:
    """Run ``hilqual report``; returns the exit code."""
    folder = Path(args.run_dir)
    if not (folder / "results.json").is_file() and (folder / "summary.json").is_file():
        from hilqual.report.sweep import render_sweep_html

        print(render_sweep_html(folder))
        return 0
    import time

    from hilqual import timings
    from hilqual.cli.progress import Progress
    from hilqual.report import build_reports
    from hilqual.report.pdf import PdfUnavailable

    progress = Progress("report", str, verbosity_of(args))
    start = time.perf_counter()
    timed = f"report:{_experiments(folder)}"  # as run-suite keys the time of its reports
    progress.stage(f"rendering {folder} ({timings.estimate(timed, 'not rendered here before')})")
    try:
        paths = build_reports(args.run_dir, html=not args.no_html, pdf=not args.no_pdf,
                              say=progress.stage)
    except PdfUnavailable as exc:
        if not args.no_html:
            print(Path(args.run_dir) / "report.html")
        print(f"hilqual: error: {exc}", file=sys.stderr)
        return 1
    timings.record(timed, time.perf_counter() - start)
    progress.stage(f"written ({time.perf_counter() - start:.1f} s)")
    for path in paths:
        print(path)
    say_font_note(lambda text: print(text, file=sys.stderr))
    return 0
