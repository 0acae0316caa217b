"""``hilqual report RUN_DIR``: re-render report.html and report.pdf from a run folder.

Reads ``results.json``, the traces and the files the run wrote; nothing is simulated.  Plots
drawn before with the same data come from the plot cache (``--no-cache``: every plot drawn);
each step is said on stderr (``--quiet``: nothing).  A sweep folder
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


__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``report`` options to ``parser``."""
    parser.add_argument("run_dir", metavar="RUN_DIR",
                        help="a run folder with results.json, or a sweep folder with summary.json")
    parser.add_argument("--no-pdf", action="store_true", help="write report.html only")
    parser.add_argument("--no-html", action="store_true", help="write report.pdf only")
    parser.add_argument("--no-cache", action="store_true",
                        help="draw every plot (do not read or fill the plot cache)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


def run(args: argparse.Namespace) -> int:
    """Run ``hilqual report``; returns the exit code."""
    folder = Path(args.run_dir)
    if not (folder / "results.json").is_file() and (folder / "summary.json").is_file():
        from hilqual.report.sweep import render_sweep_html

        print(render_sweep_html(folder))
        return 0
    from hilqual.cli.progress import Progress
    from hilqual.report import build_reports
    from hilqual.report.pdf import PdfUnavailable

    progress = Progress("report", str, -1 if args.quiet else 0)
    try:
        paths = build_reports(args.run_dir, html=not args.no_html, pdf=not args.no_pdf,
                              cache=not args.no_cache, stage=progress.stage)
    except PdfUnavailable as exc:
        if not args.no_html:
            print(Path(args.run_dir) / "report.html")
        print(f"hilqual: error: {exc}", file=sys.stderr)
        return 1
    for path in paths:
        print(path)
    if not args.no_pdf:  # said after a PDF only, as a step (--quiet: not said)
        say_font_note(progress.stage)
    return 0
