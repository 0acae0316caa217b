"""Options several commands share."""

from __future__ import annotations

import argparse

__all__ = ["add_executor_arguments", "say_font_note"]


def add_executor_arguments(parser: argparse.ArgumentParser) -> None:
    """``--jobs N`` (local worker processes) and ``--scheduler URL`` (a Dask cluster), as the
    executors (:mod:`hilqual.executors`) take them."""
    parser.add_argument("--jobs", type=int, default=1, help="local worker processes (default 1)")
    parser.add_argument("--scheduler", default=None, metavar="URL",
                        help="Dask scheduler, e.g. tcp://host:8786 (default "
                             "$HILQUAL_DASK_SCHEDULER; unset: local processes)")


def say_font_note(say) -> None:
    """``say("note: ...")`` naming the optional font library WeasyPrint did not find, if any
    (after a PDF was written)."""
    from hilqual.report.pdf import font_subset_note

    note = font_subset_note()
    if note:
        say(f"note: {note}")
