"""Plain text that fits a screen: the width to write to, wrapped lines and a wrapped table.

The width is the terminal's (``COLUMNS`` when set) or 100 columns when the output goes to a
file or a pipe.  Text is wrapped at spaces, and a long name also after ``_``, ``-``, ``/``
or ``:`` (``torque_share_at_`` / ``bandwidth_pct``), so nothing is cut: every character
printed is still there, on the next line.
"""

from __future__ import annotations

import re
import shutil

__all__ = ["screen_width", "wrap", "wrap_cell", "plain_table", "PIPED_WIDTH"]

#: the width of text written to a file or a pipe
PIPED_WIDTH = 100
#: the narrowest a table column is made (a flexible one first to the wider bound)
_MIN_COLUMN, _MIN_FLEXIBLE = 4, 12

_PIECE = re.compile(r"[^\s_/:-]*[_/:-]+|[^\s_/:-]+")


def screen_width() -> int:
    """Columns to write to: ``$COLUMNS``, the terminal's, else :data:`PIPED_WIDTH`."""
    return max(40, shutil.get_terminal_size((PIPED_WIDTH, 24)).columns)


def wrap_cell(text: str, width: int, later: int | None = None) -> list[str]:
    """``text`` in lines of at most ``width`` characters (``later``: of the lines after the
    first), broken at spaces; a word longer than a whole line is broken after ``_ - / :``
    and, failing that, split (nothing is left out)."""
    lines: list[str] = []
    line = ""

    def room() -> int:
        return max(1, width if not lines or later is None else later)

    for word in str(text).split():
        if len(line) + bool(line) + len(word) <= room():
            line += (" " if line else "") + word
            continue
        if line:
            lines.append(line)
            line = ""
        for piece in (_PIECE.findall(word) if len(word) > room() else [word]):
            if len(line) + len(piece) > room() and line:
                lines.append(line)
                line = ""
            while len(piece) > room():
                cut = room()
                lines.append(piece[:cut])
                piece = piece[cut:]
            line += piece
    return [*lines, line] if line or not lines else lines


def wrap(text: str, width: int | None = None, indent: str = "    ") -> str:
    """One logical line as screen lines, the continuation lines indented by ``indent`` more
    than the first (whose own leading spaces are kept)."""
    width = width or screen_width()
    lead = " " * (len(text) - len(text.lstrip(" ")))
    lines = wrap_cell(text, width - len(lead), width - len(lead + indent))
    return "\n".join([lead + lines[0], *(lead + indent + line for line in lines[1:])])


def _widths(rows: list[tuple], width: int, gap: int, flexible: tuple[int, ...]) -> list[int]:
    """Column widths that fit ``width``: the widest of the ``flexible`` columns narrowed
    first (to :data:`_MIN_FLEXIBLE`), then the widest of all (to :data:`_MIN_COLUMN`)."""
    widths = [max(len(str(r[i])) for r in rows) for i in range(len(rows[0]))]
    room = width - gap * (len(widths) - 1)
    for columns, least in ((flexible, _MIN_FLEXIBLE), (range(len(widths)), _MIN_COLUMN)):
        while sum(widths) > room and columns:
            widest = max(columns, key=lambda i: widths[i])
            if widths[widest] <= least:
                break
            widths[widest] -= 1
    return widths


def plain_table(rows: list[tuple], width: int, gap: int = 2,
                flexible: tuple[int, ...] = ()) -> list[list[str]]:
    """``rows`` (the header first), each as its lines of at most ``width`` characters where
    the table can be made that narrow: a cell too wide for its column continues on the
    row's next line; the ``flexible`` columns (free text) are the first narrowed."""
    if not rows:
        return []
    widths = _widths(rows, width, gap, flexible)
    blocks = []
    for row in rows:
        cells = [wrap_cell(str(c), w) for c, w in zip(row, widths)]
        blocks.append([(" " * gap).join((c[k] if k < len(c) else "").ljust(w)
                                        for c, w in zip(cells, widths)).rstrip()
                       for k in range(max(len(c) for c in cells))])
    return blocks
