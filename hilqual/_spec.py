"""Validation pieces shared by the spec files' pydantic models (identification and sweep specs)."""

from __future__ import annotations

from pydantic import AfterValidator

__all__ = ["at_least_one"]


def at_least_one(message: str) -> AfterValidator:
    """The validator of an int field that must be at least 1, for ``Annotated[int, ...]``.

    ``message`` is the error below 1 (``{value}`` stands for the value given); it names the
    key and says what a zero would mean, e.g. ``"samples must be at least 1, got {value}
    (zero samples: nothing to sweep)"``.
    """

    def check(value: int) -> int:
        if value < 1:
            raise ValueError(message.format(value=value))
        return value

    return AfterValidator(check)
