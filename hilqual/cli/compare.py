"""``hilqual compare RUN_DIR RUN_DIR [...]``: a side-by-side report of two or more runs.

Writes ``compare.html`` and ``compare.pdf`` (figure by figure, metric by metric, verdicts and
health, traces and frequency responses overlaid) into ``--out`` (default
``reports/compare-<run>-<run>...``).  Exit 0 when written, 1 when compare.pdf could not be
written (WeasyPrint or its system libraries missing; compare.html is written), 2 when a
folder or its results cannot be used.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hilqual.cli.options import say_font_note

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``compare`` options to ``parser``."""
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR",
                        help="two or more run folders with results.json")
    parser.add_argument("--out", type=Path, default=None,
                        help="folder for compare.html and compare.pdf "
                             "(default reports/compare-<run>-<run>...)")
    parser.add_argument("--no-pdf", action="store_true", help="write compare.html only")
    parser.add_argument("--no-html", action="store_true", help="write compare.pdf only")


def run(args: argparse.Namespace) -> int:
    """Run ``hilqual compare``; returns the exit code."""
    from hilqual.compare import build_comparison
    from hilqual.report.pdf import PdfUnavailable

    out = args.out or Path("reports") / ("compare-" + "-".join(Path(d).name for d in args.run_dirs))
    try:
        paths = build_comparison(args.run_dirs, out, html=not args.no_html, pdf=not args.no_pdf)
    except PdfUnavailable as exc:
        if not args.no_html:
            print(out / "compare.html")
        print(f"hilqual: error: {exc}", file=sys.stderr)
        return 1
    for path in paths:
        print(path)
    if not args.no_pdf:  # said after a PDF only
        say_font_note(lambda text: print(text, file=sys.stderr))
    return 0
