"""Options several commands share."""

from __future__ import annotations

import argparse

__all__ = ["add_executor_arguments", "check_executor_arguments", "check_path_lengths",
           "say_font_note"]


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


#: the longest file name and path Linux opens (NAME_MAX, PATH_MAX)
_NAME_MAX, _PATH_MAX = 255, 4096


def check_path_lengths(parser: argparse.ArgumentParser, args) -> None:
    """Every path option names a path the system can open (InputError naming the option)."""
    from pathlib import PurePath

    from hilqual.errors import InputError

    command = parser._subparsers._group_actions[0].choices[args.command]  # noqa: SLF001
    for action in command._actions:  # noqa: SLF001
        value = getattr(args, action.dest, None)
        for path in value if isinstance(value, list) else [value]:
            if not isinstance(path, PurePath):
                continue
            longest = max((len(part.encode()) for part in path.parts), default=0)
            if longest > _NAME_MAX or len(str(path).encode()) > _PATH_MAX:
                option = (action.option_strings or [action.metavar or action.dest])[-1]
                raise InputError(f"the path is too long ({len(str(path))} characters; a name "
                                 f"is at most {_NAME_MAX} bytes, a path {_PATH_MAX}): "
                                 f"{str(path)[:60]}...", key=option)
