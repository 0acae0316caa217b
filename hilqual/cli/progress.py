"""Progress of a long command on stderr, shared by ``sweep``, ``identify`` and ``envelope``.

On a terminal the line is redrawn in place at most twice a second (and once more when the
work is done); elsewhere -- a log, a CI job -- nothing, or a line per update with
``--verbose``; with ``--quiet`` nothing at all.  Stages (``stage``) are whole lines.
"""

from __future__ import annotations

import sys
import time
from typing import Callable

__all__ = ["Progress", "time_left", "evaluations_text"]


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


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.0f} min"


def time_left(start: float, done: int, total: int, measured: int | None = None) -> str:
    """``"about 3 min left"`` at the rate so far (``time.monotonic()`` at ``start``;
    ``measured``: how many of ``done`` took time, default all), or "" before any."""
    measured = done if measured is None else measured
    if measured <= 0 or done >= total:
        return ""
    return f"about {_duration((time.monotonic() - start) / measured * (total - done))} left"


def evaluations_text(budget: int, start: float) -> Callable[[int, int], str]:
    """The progress text of an identification: its evaluations against the search's budget
    (which the search may not spend: it stops when it converges) and the time left at most."""
    def describe(computed: int, reused: int) -> str:
        done = computed + reused
        counts = f"{computed} computed, {reused} reused"
        if done >= budget:
            return f"{done} evaluations ({counts}): the search's budget of {budget} is spent"
        left = time_left(start, done, budget, computed)
        return (f"{done}/{budget} evaluations of the search's budget at most ({counts}"
                + (f"; {left} at most" if left else "") + ")")
    return describe
