"""Options several commands share."""

from __future__ import annotations

import argparse

__all__ = ["add_executor_arguments", "check_executor_arguments", "say_font_note"]


def add_executor_arguments(parser: argparse.ArgumentParser) -> None:
    """``--jobs N`` (local worker processes) and ``--scheduler URL`` (a Dask cluster), as the
    executors (:mod:`hilqual.executors`) take them."""
    parser.add_argument("--jobs", type=int, default=1, help="local worker processes (default 1)")
    parser.add_argument("--scheduler", default=None, metavar="URL",
                        help="Dask scheduler, e.g. tcp://host:8786 (default "
                             "$HILQUAL_DASK_SCHEDULER; unset: local processes)")


def check_executor_arguments(args) -> None:
    """``--jobs`` within its bounds and ``--scheduler`` (or $HILQUAL_DASK_SCHEDULER) an
    address, before anything runs (InputError naming the option)."""
    import os

    from hilqual.executors import SCHEDULER_ENV, check_jobs, check_scheduler_address

    check_jobs(getattr(args, "jobs", 1))
    scheduler = getattr(args, "scheduler", None)
    check_scheduler_address(scheduler or os.environ.get(SCHEDULER_ENV) or None,
                            "--scheduler" if scheduler else SCHEDULER_ENV)


def say_font_note(say) -> None:
    """``say("note: ...")`` naming the optional font library WeasyPrint did not find, if any
    (after a PDF was written)."""
    from hilqual.report.pdf import font_subset_note

    note = font_subset_note()
    if note:
        say(f"note: {note}")
