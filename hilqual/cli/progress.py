"""Progress of a long command on stderr, shared by ``sweep``, ``identify`` and ``envelope``.

On a terminal the line is redrawn in place at most twice a second (and once more when the
work is done); elsewhere -- a log, a CI job -- nothing, or a line per update with
``--verbose``; with ``--quiet`` nothing at all.  Stages (``stage``) are whole lines.
"""

from __future__ import annotations

import sys
import time
from typing import Callable

__all__ = ["Progress"]


class Progress:
    """``name: describe(*counts)`` on stderr.

    ``describe`` turns the counts the runner reports into text; ``finished(*counts)`` says
    whether they are the last (the line is then ended).  ``verbosity``: -1 quiet, 0 normal,
    1 verbose (a line per update when stderr is not a terminal).
    """

    def __init__(self, name: str, describe: Callable[..., str], verbosity: int = 0,
                 finished: Callable[..., bool] | None = None) -> None:
        self.name, self.describe, self.finished = name, describe, finished
        self.verbosity = verbosity
        self.redraw = sys.stderr.isatty() and verbosity >= 0
        self.last = 0.0
        self.open = False  # a redrawn line without its newline yet

    def stage(self, text: str) -> None:
        if self.verbosity >= 0:
            self.end()
            print(f"{self.name}: {text}", file=sys.stderr, flush=True)

    def __call__(self, *counts) -> None:
        text = f"{self.name}: {self.describe(*counts)}"
        final = self.finished is not None and self.finished(*counts)
        if self.verbosity > 0 and not self.redraw:
            print(text, file=sys.stderr, flush=True)
        elif self.redraw:
            now = time.monotonic()
            if now - self.last > 0.5 or final:
                self.last = now
                print(f"\r{text}", end="\n" if final else "", file=sys.stderr, flush=True)
                self.open = not final

    def end(self) -> None:
        """End a redrawn line (before other output)."""
        if self.open:
            print(file=sys.stderr, flush=True)
            self.open = False
