"""Signal generators of the catalogue: declarative specs parsed once into SI floats.

A catalogue entry writes a signal as a TOML inline table with unit strings, e.g.::

    reference = {kind = "chirp", offset = "0.1 normalized", amplitude = "0.03 normalized",
                 f0 = "0.5 Hz", f1 = "30 Hz", start = "1 s", stop = "11 s"}

:func:`parse_signal` validates it (unknown key, missing unit, wrong dimension, negative
duration, frequency above the Nyquist frequency of the 1 kHz controller are errors) into a
frozen spec whose fields are SI floats; ``spec.wording`` keeps the original text for reports
(PyBaMM ``experiment/step`` style).  ``spec.sample(t)`` evaluates it on a time grid.

Kinds (``kind = ...``) and their keys; *level* keys take the unit of the signal
(pressure, speed, or the bare 3…9 V valve command):

========== ===================================================================================
hold       ``value``
step       ``initial`` and either ``final`` + ``at`` (time) or ``steps = [[time, level], ...]``
staircase  ``levels = [level, ...]``, ``dwell`` (time per level), ``start`` (default 0 s)
ramp       ``initial``, ``final``, ``start``, ``stop``; constant outside [start, stop]
sine       ``offset``, ``amplitude``, ``frequency``, ``start`` (0 s), ``stop`` (none),
           ``phase`` (``"0 deg"``); ``offset`` outside [start, stop]
chirp      ``offset``, ``amplitude``, ``f0``, ``f1``, ``start``, ``stop``,
           ``sweep = "linear" | "logarithmic"``; ``offset`` outside [start, stop]
sequence   ``points = [[time, level], ...]``, ``interpolation = "previous" | "linear"``
========== ===================================================================================

The kinds are in :mod:`hilqual.catalogue.signal_kinds`, the machinery they share (the kept
wording, the range check, the parse of times [s] and frequencies [Hz]) in
:mod:`hilqual.catalogue.signal_base`; the kinds and their base class are importable from
here.  This module puts them together as the signal types of a unit (:func:`signal_type`) and
turns pydantic's errors into :class:`~hilqual.errors.CatalogueError` s that name the file, the
experiment and the key.
"""

from __future__ import annotations

import functools
import re
from typing import Annotated, Any, Union

from pydantic import Discriminator, Tag, TypeAdapter, ValidationError

from hilqual.catalogue.signal_base import (
    CONTROLLER_RATE_HZ,
    NYQUIST_HZ,
    VALVE_COMMAND_RANGE_V,
    SignalSpec,
    render_inline_table,
)
from hilqual.catalogue.signal_kinds import KINDS, Chirp, Hold, Ramp, Sequence, Sine, Staircase, Step
from hilqual.errors import CatalogueError, did_you_mean

__all__ = [
    "CONTROLLER_RATE_HZ",
    "NYQUIST_HZ",
    "VALVE_COMMAND_RANGE_V",
    "SIGNAL_EXAMPLES",
    "SignalSpec",
    "Hold",
    "Step",
    "Staircase",
    "Ramp",
    "Sine",
    "Chirp",
    "Sequence",
    "KINDS",
    "signal_type",
    "tag_of",
    "dotted_key",
    "parse_signal",
    "render_inline_table",
    "catalogue_error_from_validation",
]

#: One valid entry per kind, shown in parse errors.
SIGNAL_EXAMPLES = {
    "hold": '{kind = "hold", value = "300 psi"}',
    "step": '{kind = "step", initial = "500 psi", final = "300 psi", at = "1 s"}',
    "staircase": '{kind = "staircase", levels = ["200 psi", "500 psi"], dwell = "2 s"}',
    "ramp": '{kind = "ramp", initial = "0 normalized", final = "0.1 normalized", '
    'start = "1 s", stop = "2 s"}',
    "sine": '{kind = "sine", offset = "300 psi", amplitude = "50 psi", frequency = "2 Hz"}',
    "chirp": '{kind = "chirp", offset = "0.1 normalized", amplitude = "0.03 normalized", '
    'f0 = "0.5 Hz", f1 = "30 Hz", start = "1 s", stop = "11 s"}',
    "sequence": '{kind = "sequence", points = [["0 s", 6.0], ["2 s", 5.25]]}',
}
_KIND_NAMES = ", ".join(SIGNAL_EXAMPLES)


def tag_of(field: str):
    """A discriminator reading ``field`` and tagging the member ``"field=value"``.

    The tag appears in pydantic error locations; :func:`dotted_key` drops such parts.
    """
    def discriminate(value: Any) -> str | None:
        found = value.get(field) if isinstance(value, dict) else getattr(value, field, None)
        return None if found is None else f"{field}={found}"

    return discriminate


@functools.lru_cache(maxsize=None)
def signal_type(unit: str, bare_levels: bool = False,
                limits: tuple[float, float] | None = None):
    """The discriminated union of signal specs whose levels are in ``unit``.

    Parameters
    ----------
    unit : str
        Unit the levels are converted to (``"Pa"``, ``"rad/s"``, ``"V"``).
    bare_levels : bool
        Accept bare numbers as levels in ``unit`` (the valve command ``6.0`` [V]).
    limits : (float, float), optional
        Allowed range of every level (``VALVE_COMMAND_RANGE_V`` for the valve).
    """
    suffix = f"[{unit}]"
    members = tuple(
        Annotated[type(cls.__name__ + suffix, (cls,), {
            "__module__": __name__, "__qualname__": cls.__qualname__ + suffix,
            "level_unit": unit, "bare_levels": bare_levels, "level_limits": limits,
        }), Tag(f"kind={cls.model_fields['kind'].annotation.__args__[0]}")]
        for cls in KINDS
    )
    return Annotated[Union[members], Discriminator(
        tag_of("kind"), custom_error_type="signal_kind",
        custom_error_message=f"a signal needs kind = one of {_KIND_NAMES}",
    )]


def _example_for(data: Any) -> str:
    kind = data.get("kind") if isinstance(data, dict) else None
    if kind in SIGNAL_EXAMPLES:
        return SIGNAL_EXAMPLES[kind]
    return "one of " + "; ".join(SIGNAL_EXAMPLES.values())


def dotted_key(loc: tuple, prefix: str = "") -> str:
    """pydantic error location → ``"metrics[0].name"``, without discriminator tags."""
    key = prefix
    for item in loc:
        if isinstance(item, int):
            key += f"[{item}]"
        elif "=" not in str(item):
            key += ("." if key else "") + str(item)
    return key


def catalogue_error_from_validation(exc: ValidationError, *, file, experiment: str | None,
                                    prefix: str = "", example: str = "",
                                    known_keys=None) -> CatalogueError:
    """Turn the first pydantic error into a CatalogueError naming file, experiment and key.

    ``known_keys(loc)``: the valid keys beside an unknown one (for a "did you mean")."""
    error = exc.errors()[0]
    key = dotted_key(error["loc"], prefix) or None
    last = key.rsplit(".", 1)[-1] if key else ""
    message = error["msg"].removeprefix("Value error, ")
    nested = re.match(r"(options(?:\.\w+)?): (.*)", message, re.S)
    if nested and key:  # a metric's typed options name the option they refuse
        key, message = f"{key}.{nested.group(1)}", nested.group(2)
    if error["type"] == "extra_forbidden":
        message = f"unknown key {last!r}"
        known = list(known_keys(error["loc"][:-1])) if known_keys else []
        if known:
            hint = did_you_mean(last, known)
            message += (f" ({hint})" if hint else "") + \
                f"; the keys here are {', '.join(known)}"
    elif error["type"] == "missing":
        message = f"missing required key {last!r}"
    who = f"experiment {experiment!r}" if experiment else "experiment (no id)"
    text = f"{who}: {message}"
    if example:
        text += f". Example of a valid entry: {example}"
    return CatalogueError(text, file=file, key=key)


def parse_signal(table: Any, *, unit: str, bare_levels: bool = False,
                 limits: tuple[float, float] | None = None, file=None,
                 experiment: str | None = None, key: str = ""):
    """Validate one signal inline table into a frozen spec with SI fields.

    Raises
    ------
    CatalogueError
        Naming ``file``, ``experiment`` and the dotted ``key`` of the bad entry, with an
        example of a valid entry of that kind.
    """
    adapter = TypeAdapter(signal_type(unit, bare_levels, limits))
    try:
        return adapter.validate_python(table)
    except ValidationError as exc:
        raise catalogue_error_from_validation(
            exc, file=file, experiment=experiment, prefix=key, example=_example_for(table)
        ) from None
