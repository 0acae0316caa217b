"""A table of floats as CSV text, each value as ``"%.7g" % value``, compiled.

:func:`csv_bytes` gives exactly the bytes of ``numpy.savetxt(handle, values, fmt="%.7g",
delimiter=",", header=header, comments="")`` (the suite's trace files), about four times
faster: numpy formats row by row through Python's ``%`` operator, which was most of a suite
task's time for a 35-column, 1 kHz trace.

How a value is written (Python's ``%g`` at precision 7): round the value to 7 significant
decimal digits (the exact binary value, ties to even), then if its decimal exponent ``X``
(after rounding) is in ``[-4, 7)`` write it in fixed notation with ``6 - X`` decimals, else
as ``d.dddddde±XX``; trailing zeros of the fraction are removed, and the point when nothing
is left after it.  ``nan``, ``inf``, ``-inf``; ``-0`` for negative zero.

The rounding is exact, not approximate: the value is scaled to ``[1e6, 1e7)`` by an exact
power of ten in one correctly rounded multiplication or division (error under 1e-9 there),
so its rounding to an integer is certain unless its fraction is within :data:`TIE_MARGIN`
of one half.  Those values (ties and near-ties: decimal values such as a sensor's quantum
steps, 0.4 % of a suite's trace values), and values whose scale would need a power of ten
beyond ``1e22`` (below ~1e-16 or above ~1e29 in size), are formatted by Python's ``%``
operator itself and put in their place.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["csv_bytes", "TIE_MARGIN"]

#: how close to one half the scaled value's fraction may come before Python formats it
#: (the scaling's error is below 1e-9: a thousand times inside the margin)
TIE_MARGIN = 1e-6
#: the significant digits of ``%.7g``
DIGITS = 7
#: 10**0 ... 10**22: every one exact in float64
_POWERS = np.array([10.0 ** k for k in range(23)])
#: the longest value: "-1.234567e-308"
_LONGEST = 14


@numba.njit(cache=True)
def _scaled(a, powers):
    """(7-digit integer, decimal exponent, exact) of a positive finite value ``a``."""
    # log10(2) * the binary exponent: the decimal exponent or one below it
    exponent = int(math.floor((math.frexp(a)[1] - 1) * 0.30102999566398120))
    for _ in range(3):  # at most one step up (and one more near a power of ten)
        k = exponent - (DIGITS - 1)
        if k > 22 or k < -22:
            return 0, 0, False
        s = a / powers[k] if k >= 0 else a * powers[-k]
        if s < 1e6:
            exponent -= 1
        elif s >= 1e7:
            exponent += 1
        else:
            whole = math.floor(s)
            fraction = s - whole
            if abs(fraction - 0.5) < TIE_MARGIN:
                return 0, 0, False
            digits = int(whole) + (1 if fraction > 0.5 else 0)
            if digits == 10_000_000:
                return 1_000_000, exponent + 1, True
            return digits, exponent, True
    return 0, 0, False


@numba.njit(cache=True)
def _put_number(buffer, at, x, digits, exponent, text):
    """Write ``%.7g`` of a finite, non-zero value ``x`` that :func:`_scaled` rounded exactly to
    ``digits`` at ``exponent`` (``text``: room for its 7 digits)."""
    if x < 0.0:
        buffer[at] = 45  # '-'
        at += 1
    for j in range(DIGITS - 1, -1, -1):
        text[j] = 48 + digits % 10
        digits //= 10
    last = DIGITS - 1  # the last significant digit once trailing zeros are dropped
    while last > 0 and text[last] == 48:
        last -= 1
    if -4 <= exponent < DIGITS:
        if exponent >= 0:
            for j in range(exponent + 1):
                buffer[at] = text[j]
                at += 1
            if last > exponent:
                buffer[at] = 46  # '.'
                at += 1
                for j in range(exponent + 1, last + 1):
                    buffer[at] = text[j]
                    at += 1
        else:
            buffer[at], buffer[at + 1] = 48, 46  # "0."
            at += 2
            for _ in range(-exponent - 1):
                buffer[at] = 48
                at += 1
            for j in range(last + 1):
                buffer[at] = text[j]
                at += 1
        return at
    buffer[at] = text[0]
    at += 1
    if last > 0:
        buffer[at] = 46
        at += 1
        for j in range(1, last + 1):
            buffer[at] = text[j]
            at += 1
    buffer[at] = 101  # 'e'
    buffer[at + 1] = 45 if exponent < 0 else 43  # '-' or '+'
    at += 2
    size = abs(exponent)
    if size >= 100:
        buffer[at] = 48 + size // 100
        at += 1
    buffer[at], buffer[at + 1] = 48 + (size // 10) % 10, 48 + size % 10
    return at + 2


@numba.njit(cache=True)
def _body(values, powers):
    """The CSV rows, but for the values :func:`_scaled` cannot round exactly: (text, the
    flat index of each such value, where its text goes)."""
    rows, columns = values.shape
    buffer = np.empty(rows * columns * (_LONGEST + 1), dtype=np.uint8)
    left_index = np.empty(rows * columns, dtype=np.int64)
    left_at = np.empty(rows * columns, dtype=np.int64)
    at, k = 0, 0
    text = np.empty(DIGITS, dtype=np.uint8)
    for i in range(rows):
        for j in range(columns):
            x = values[i, j]
            if j:
                buffer[at] = 44  # ','
                at += 1
            if math.isnan(x):
                buffer[at], buffer[at + 1], buffer[at + 2] = 110, 97, 110  # "nan"
                at += 3
            elif math.isinf(x):
                if x < 0.0:
                    buffer[at] = 45
                    at += 1
                buffer[at], buffer[at + 1], buffer[at + 2] = 105, 110, 102  # "inf"
                at += 3
            elif x == 0.0:
                if math.copysign(1.0, x) < 0.0:
                    buffer[at] = 45
                    at += 1
                buffer[at] = 48
                at += 1
            else:
                digits, exponent, exact = _scaled(abs(x), powers)
                if exact:
                    at = _put_number(buffer, at, x, digits, exponent, text)
                else:  # left to Python
                    left_index[k], left_at[k] = i * columns + j, at
                    k += 1
        buffer[at] = 10  # '\n'
        at += 1
    return buffer[:at], left_index[:k], left_at[:k]


def csv_bytes(values: np.ndarray, header: str) -> bytes:
    """``header`` and the rows of ``values`` (2-D float) as ``numpy.savetxt`` writes them with
    ``fmt="%.7g"``, ``delimiter=","`` and ``comments=""`` (the header encoded as latin-1)."""
    values = np.ascontiguousarray(values, dtype=np.float64)
    buffer, left_index, left_at = _body(values, _POWERS)
    text = buffer.tobytes()
    parts, done = [(header + "\n").encode("latin-1")], 0
    for value, at in zip(values.ravel()[left_index].tolist(), left_at.tolist()):
        parts += [text[done:at], ("%.7g" % value).encode("ascii")]
        done = at
    parts.append(text[done:])
    return b"".join(parts)
