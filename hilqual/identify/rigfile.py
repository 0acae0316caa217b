"""The identified rig file (and environment files): a copy with each identified value changed.

The copy keeps every comment, value and source of the original (``tomlkit`` edits the parsed
document in place); each identified entry gets its new value (6 significant digits, in the
unit the rig schema stores it in), a source that says how it was found and what it was, its
``uncertain`` declaration unchanged (the bounds), and ``fitted_to`` = the training figures:
those figures' verdicts are *fitted* from now on.  ``meta.name``
becomes ``<name>-identified-<id>``.  The copy must load with the rig-file loader before it is
written (:func:`write_identified_rig`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import tomlkit

from hilqual.identify.parameters import Parameter

__all__ = ["identified_text", "write_identified_rig", "write_identified_environment",
           "rounded_values"]

#: significant digits of an identified value in the written file
DIGITS = 6


def rounded_values(parameters: Sequence[Parameter], values: Sequence[float]) -> list[float]:
    """The values as the file will hold them [SI]: 6 significant digits in the written unit,
    clipped into the searched range."""
    out = []
    for p, v in zip(parameters, values):
        written = float(f"{v / p.per_unit:.{DIGITS}g}") * p.per_unit
        out.append(min(max(written, p.low), p.high))
    return out


def identified_text(parameter: Parameter, value: float) -> str | float:
    """The value [SI] as the identified file writes it."""
    written = float(f"{value / parameter.per_unit:.{DIGITS}g}")
    return written if not parameter.unit else f"{written:.{DIGITS}g} {parameter.unit}"


def _source(parameter: Parameter, entry, identification: str, training: Sequence[str]) -> str:
    was_value = entry.get("value")
    was_source = entry.get("source", "")
    return (f"identified by hilqual identify ({identification}) on figures "
            f"{', '.join(training)} within [{parameter.declared.texts['low']}, "
            f"{parameter.declared.texts['high']}]; was {was_value} ({was_source})")


def _update(entry, parameter: Parameter, value: float, identification: str,
            training: Sequence[str]) -> None:
    source = _source(parameter, entry, identification, training)
    entry["value"] = identified_text(parameter, value)
    entry["source"] = source
    entry["fitted_to"] = list(training)


def write_identified_rig(original: str | Path, target: Path, parameters: Sequence[Parameter],
                         values: Sequence[float], *, identification: str,
                         training: Sequence[str]) -> Path:
    """Write the identified copy of the rig file ``original`` to ``target`` (rig parameters
    only; ``values`` in SI), after checking that it loads.

    Raises
    ------
    RigFileError
        The copy does not load (nothing is written then).
    """
    from hilqual.rig.params import rig_from_mapping

    document = tomlkit.parse(Path(original).read_text(encoding="utf-8"))
    for parameter, value in zip(parameters, values):
        if parameter.target != "rig":
            continue
        section, _, key = parameter.name.partition(".")
        _update(document[section][key], parameter, value, identification, training)
    meta = document["meta"]
    meta["name"] = f"{meta.get('name', Path(original).stem)}-identified-{identification}"
    text = tomlkit.dumps(document)
    rig_from_mapping(tomlkit.parse(text).unwrap(), file=str(target))  # raises if it cannot load
    _write(target, text)
    return target


def write_identified_environment(original: Path, target: Path, parameters: Sequence[Parameter],
                                 values: Sequence[float], *, stem: str, identification: str,
                                 training: Sequence[str]) -> Path:
    """Write the identified copy of one environment parameter file (its parameters only)."""
    from hilqual.environments.base import load_parameter_file
    from hilqual.identify.parameters import environment_files

    document = tomlkit.parse(Path(original).read_text(encoding="utf-8"))
    sections = environment_files()[stem][1]
    for parameter, value in zip(parameters, values):
        if parameter.target != "environment" or parameter.file != stem:
            continue
        for section in sections:
            if parameter.name in document.get(section, {}):
                _update(document[section][parameter.name], parameter, value, identification,
                        training)
    text = tomlkit.dumps(document)
    tmp = target.with_name(target.name + ".check")
    tmp.write_text(text, encoding="utf-8")
    try:
        load_parameter_file(tmp, sections)  # raises if it cannot load
    finally:
        tmp.unlink()
    _write(target, text)
    return target


def _write(target: Path, text: str) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(target.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(target)

