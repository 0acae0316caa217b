"""Exception classes of hilqual.

Every error caused by what a user gave us (a rig file, a catalogue entry, a
recorded trace, a command-line value) is an :class:`InputError`, which the
command line turns into exit code 2 with a message naming the file, the key
and the problem.  Errors subclass built-ins so callers may catch them as such
(as scipy's do).
"""

from __future__ import annotations

import difflib
from typing import Iterable

__all__ = [
    "HilqualError",
    "InputError",
    "RigFileError",
    "CatalogueError",
    "TraceError",
    "SimulationError",
    "failure_text",
    "did_you_mean",
]


class HilqualError(Exception):
    """Base class of every hilqual error."""


class InputError(HilqualError, ValueError):
    """Bad input from a user: a file, a key or a value that cannot be used.

    Parameters
    ----------
    problem : str
        What is wrong, in words a user understands.
    file : str, optional
        The file the bad input came from.
    key : str, optional
        The dotted key, column or option that is wrong.
    """

    def __init__(self, problem: str, *, file: str | None = None, key: str | None = None):
        self.problem = problem
        self.file = None if file is None else str(file)
        self.key = key
        super().__init__(self._message())

    def _message(self) -> str:
        where = []
        if self.file:
            where.append(self.file)
        if self.key:
            where.append(f"key '{self.key}'")
        prefix = ": ".join([", ".join(where)]) if where else ""
        return f"{prefix}: {self.problem}" if prefix else self.problem


class RigFileError(InputError):
    """A rig file that cannot be loaded or validated."""


class CatalogueError(InputError):
    """A malformed experiment catalogue or reference-figure file."""


class TraceError(InputError):
    """A recorded or reference trace that cannot be analysed (NaN, bad time, missing column)."""


class SimulationError(HilqualError, RuntimeError):
    """A simulation that diverged or produced non-finite values.

    The suite reports it as an ``error`` verdict for that experiment and runs on.
    """


def failure_text(exc: BaseException) -> str:
    """What a run records when one task of it fails and the rest go on: ``simulation error:
    ...`` (diverged), ``input error: ...`` (a value the task could not use) or ``unexpected
    <type>: ...`` (anything else, a bug or a failed fit)."""
    if isinstance(exc, SimulationError):
        return f"simulation error: {exc}"
    if isinstance(exc, InputError):
        return f"input error: {exc}"
    return f"unexpected {type(exc).__name__}: {exc}"


def did_you_mean(word: str, choices: Iterable[str], *, n: int = 1, cutoff: float = 0.6) -> str:
    """``"did you mean 'x'?"`` (or ``"... 'x' or 'y'?"`` for ``n`` > 1) for the closest of
    ``choices`` to ``word`` by :func:`difflib.get_close_matches`; ``""`` when none is close.

    The one wording of every "unknown key" message's hint; callers place it in their sentence.

    Examples
    --------
    >>> did_you_mean("presure", ["pressure", "speed"])
    "did you mean 'pressure'?"
    >>> did_you_mean("zzz", ["pressure"])
    ''
    """
    near = difflib.get_close_matches(str(word), [str(c) for c in choices], n=n, cutoff=cutoff)
    return f"did you mean {' or '.join(map(repr, near))}?" if near else ""
