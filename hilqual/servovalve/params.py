"""Servo-valve rig files: the load simulator of Ramden et al., every value with unit and source.

A servo-valve rig file (``reference_data/rigs/servo-valve-ramden.toml``) says
``[meta] type = "servo_valve"`` (so :func:`hilqual.adapters.make_adapter` can tell it from a
motor-pair rig file) and names, in ``[bench]``, the motor-rig file whose test bench it shares:
the PVG 32 valve under test and its pump flow, the port hoses, the oil, the pressure
transducers, the controller step, and the gear-motor displacement by which the catalogue's
"speed" references (the motor rig's language) are read as port flows.  Its own sections hold
what the servo-valve rig adds: the servo valves, their supplies, the flow meter and the port
controllers.  Entries are written as in a motor-rig file,
``key = { value = "80 Hz", source = "..." , fitted_to = ["K2"] }`` (or a bare quantity
string for a what-if), and read by :mod:`hilqual.rigfile` as a motor-rig file is; unknown
sections or keys, missing values, wrong dimensions and values out of bounds are
:class:`~hilqual.errors.RigFileError` naming the file and the dotted key.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

from hilqual._toml import read_toml
from hilqual.errors import RigFileError
from hilqual.paths import RIGS_DIR
from hilqual.rigfile import NON_NEGATIVE, POSITIVE, ParameterSpec, did_you_mean, parse_sections

__all__ = ["ServoRig", "SERVO_SCHEMA", "RIG_TYPE", "load_servo_rig", "is_servo_rig_file",
           "resolve_rig_file"]

#: ``[meta] type`` of a servo-valve rig file
RIG_TYPE = "servo_valve"

_POS, _NONNEG, _FLAG = POSITIVE, NON_NEGATIVE, ("0", 1.0)
_s = ParameterSpec

#: section -> key -> :class:`~hilqual.rigfile.ParameterSpec` (SI unit, bounds, meaning), as
#: :data:`hilqual.rig.RIG_SCHEMA`.
SERVO_SCHEMA: dict[str, dict[str, ParameterSpec]] = {
    "numerics": {
        "plant_substep": _s("s", _POS, "plant integration sub-step (the bench's controller "
                            "step must be a whole number of them)"),
    },
    "servo_valve": {
        "rated_flow": _s("m^3/s", _POS, "flow of one metering land at its rated drop, full opening"),
        "rated_pressure_drop": _s("Pa", _POS, "drop across one land at the rated flow"),
        "natural_frequency": _s("Hz", _POS, "spool natural frequency (-90 deg of the spool)"),
        "damping": _s("dimensionless", _POS, "spool damping ratio"),
        "null_leakage": _s("m^3/s", _NONNEG, "leakage past a closed land at the rated supply drop"),
        "leakage_pressure_drop": _s("Pa", _POS, "drop at which null_leakage is stated"),
    },
    "servo_supply": {
        "extra_supply": _s("dimensionless", _FLAG, "1: the high-pressure extra supply is fitted"),
        "extra_pressure": _s("Pa", _POS, "pressure of the extra supply feeding the supply valves"),
        "charge_pressure": _s("Pa", _POS, "low-pressure feed of the supply valves without it"),
        "starved_time": _s("s", _POS, "a supply valve saturated this long: not emulated"),
    },
    "flow_meter": {
        "nominal_flow": _s("m^3/s", _POS, "flow of the meter orifice at its nominal drop"),
        "nominal_pressure_drop": _s("Pa", _POS, "drop across the meter orifice at nominal flow"),
        "zero_offset": _s("Pa", (None, None), "zero error of the differential transducer"),
        "noise": _s("Pa", _NONNEG, "noise (std) of the differential transducer"),
        "transition_pressure": _s("Pa", _POS, "rounding of the square root near zero drop"),
    },
    "servo_controller": {
        "pressure_gain": _s("m^3/(s*Pa)", _POS, "flow demand per pressure error"),
        "maximum_gain_ratio": _s("dimensionless", ("1", None), "cap of the flow-scheduled gain / k_p"),
        "derivative_time": _s("s", _NONNEG, "lead: T_d of the filtered error rate (0: P only)"),
        "derivative_cutoff": _s("Hz", _POS, "first-order filter of the error rate"),
        "feedforward_cutoff": _s("Hz", _POS, "filter of the metered flow fed forward"),
        "minimum_valve_drop": _s("Pa", _POS, "smallest drop the valve inverse divides by"),
        "table_leakage": _s("m^3/s", _NONNEG, "null leakage of a land as the flow table holds it"),
    },
}
_META_KEYS = {"name", "type", "description", "citation"}
#: the fields of a servo-valve rig entry (no ``uncertain``: identification moves the motor rig)
_ENTRY_FIELDS = ("value", "source", "fitted_to")


@dataclass(frozen=True)
class ServoRig:
    """A validated servo-valve rig: its own SI values and the bench rig it shares.

    Attributes
    ----------
    name, file : str
    meta : Mapping[str, str]  ``[meta]`` as written
    values : Mapping[str, Mapping[str, float]]  section -> key -> SI value (own sections)
    sources, texts : Mapping[str, str]  dotted key -> source / value as written
    fitted_to : Mapping[str, tuple[str, ...]]  dotted key -> figures a value was chosen with
    bench : hilqual.rig.RigParameters  the motor-rig file of the shared test bench
    sha256 : str  hash of every SI value (own and bench): a changed value, a changed hash
    """

    name: str
    file: str
    meta: Mapping[str, str]
    values: Mapping[str, Mapping[str, float]]
    sources: Mapping[str, str]
    texts: Mapping[str, str]
    fitted_to: Mapping[str, tuple[str, ...]]
    bench: Any
    sha256: str

    def __getitem__(self, dotted_key: str) -> float:
        """An own value (``"servo_valve.natural_frequency"``) or a bench value."""
        section, _, key = dotted_key.partition(".")
        if section in self.values:
            return self.values[section][key]
        return self.bench[dotted_key]

    @property
    def extra_supply(self) -> bool:
        return self.values["servo_supply"]["extra_supply"] >= 0.5

    def harness_parameters(self):
        """The values the harness side reads, as one :class:`hilqual.rig.RigParameters`.

        The bench's sections (controller step, displacement and nominal speed for the
        environments, sensor ranges) and this rig's own, under this rig's name, file and
        hash; ``fitted_to`` holds this rig's and those of the bench values its physics reads
        (:data:`BENCH_SECTIONS_USED`: the valve and hose values chosen with motor-rig figures,
        e.g. the compensator with P4), so verdicts on those figures read *fitted* here too.  It is not a motor rig: :func:`hilqual.rig.simulate` is
        never given it.
        """
        values = {**{s: dict(t) for s, t in self.bench.values.items()},
                  **{s: dict(t) for s, t in self.values.items()}}
        return dataclasses.replace(
            self.bench, name=self.name, file=self.file, meta=self.meta, sha256=self.sha256,
            values=MappingProxyType({s: MappingProxyType(t) for s, t in values.items()}),
            sources=MappingProxyType({**self.bench.sources, **self.sources}),
            texts=MappingProxyType({**self.bench.texts, **self.texts}),
            fitted_to=MappingProxyType({**{k: v for k, v in self.bench.fitted_to.items()
                                            if _bench_key_used(k)}, **self.fitted_to}))

    def with_overrides(self, overrides: Mapping[str, Any]) -> "ServoRig":
        """A new rig with values replaced: own keys here, any other key on the bench rig
        (``valve.compensator_time_constant``); unknown keys are RigFileErrors."""
        own = {k: v for k, v in overrides.items() if k.partition(".")[0] in SERVO_SCHEMA}
        bench = {k: v for k, v in overrides.items() if k not in own}
        raw = {s: {k: {"value": self.texts[f"{s}.{k}"], "source": self.sources[f"{s}.{k}"]}
                   for k in keys} for s, keys in SERVO_SCHEMA.items()}
        for dotted, text in own.items():
            section, _, key = dotted.partition(".")
            if key not in SERVO_SCHEMA[section]:
                raise RigFileError(_unknown(dotted), file=self.file, key=dotted)
            raw[section][key] = {"value": text, "source": "override"}
        values, sources, texts, fitted = _parse_sections(raw, self.file)
        fitted = {k: v for k, v in self.fitted_to.items() if k not in own}
        return _build(self.name, self.file, self.meta, values, sources, texts, fitted,
                      self.bench.with_overrides(bench) if bench else self.bench)


#: the bench's sections the servo-valve rig's physics reads (not its motors' or controllers')
BENCH_SECTIONS_USED = ("timing", "hose", "oil", "valve", "sensors", "thermal")


def _bench_key_used(dotted: str) -> bool:
    return dotted.partition(".")[0] in BENCH_SECTIONS_USED or dotted == "supply.flow_reference"


def resolve_rig_file(spec: str | Path) -> Path | None:
    """A rig file path or a name of ``reference_data/rigs/`` -> the file, or None."""
    candidate = Path(spec)
    if candidate.is_file():
        return candidate
    named = RIGS_DIR / f"{spec}.toml"
    return named if named.is_file() else None


def is_servo_rig_file(spec: str | Path | None) -> bool:
    """Whether ``spec`` (a path or a rig name) is a TOML file with ``[meta] type =
    "servo_valve"`` (read cheaply; a broken file is left to the loader that owns it)."""
    if spec is None:
        return False
    path = resolve_rig_file(spec)
    if path is None or path.suffix.lower() != ".toml":
        return False
    try:
        raw = read_toml(path, what="rig file", error=RigFileError)
    except RigFileError:
        return False
    meta = raw.get("meta")
    return isinstance(meta, dict) and meta.get("type") == RIG_TYPE


def load_servo_rig(spec: str | Path, overrides: Mapping[str, Any] | None = None) -> ServoRig:
    """Load and validate a servo-valve rig file (a path or a rig name).

    ``overrides``: dotted key -> quantity string, own keys or bench keys (``--set``).
    """
    from hilqual.rig import load_rig

    path = resolve_rig_file(spec)
    if path is None:
        raise RigFileError("no such rig file (give a path or a name in reference_data/rigs/)",
                           file=str(spec))
    file = str(path)
    raw = read_toml(path, what="rig file", error=RigFileError)
    meta = _meta(raw, file)
    for section in raw:
        if section not in SERVO_SCHEMA and section not in ("meta", "bench"):
            raise RigFileError("unknown section (a servo-valve rig has: meta, bench, "
                               f"{', '.join(SERVO_SCHEMA)})", file=file, key=section)
    values, sources, texts, fitted = _parse_sections(raw, file)
    bench = load_rig(_bench_path(raw, path))
    rig = _build(meta["name"], file, meta, values, sources, texts, fitted, bench)
    return rig.with_overrides(overrides) if overrides else rig


def _meta(raw: Mapping, file: str) -> dict[str, str]:
    meta = raw.get("meta")
    if not isinstance(meta, Mapping):
        raise RigFileError("missing section", file=file, key="meta")
    unknown = set(meta) - _META_KEYS
    if unknown:
        raise RigFileError(f"unknown key (allowed: {', '.join(sorted(_META_KEYS))})", file=file,
                           key=f"meta.{sorted(unknown)[0]}")
    if meta.get("type") != RIG_TYPE:
        raise RigFileError(f'must be "{RIG_TYPE}"', file=file, key="meta.type")
    out = {k: str(v) for k, v in meta.items()}
    out.setdefault("name", Path(file).stem)
    return out


def _bench_path(raw: Mapping, path: Path) -> Path:
    bench = raw.get("bench")
    if not isinstance(bench, Mapping) or not isinstance(bench.get("rig"), str):
        raise RigFileError('missing: bench = { rig = "gatech-2005", source = "..." }',
                           file=str(path), key="bench.rig")
    extra = set(bench) - {"rig", "source"}
    if extra:
        raise RigFileError("unknown key (allowed: rig, source)", file=str(path),
                           key=f"bench.{sorted(extra)[0]}")
    relative = path.parent / bench["rig"]
    found = resolve_rig_file(relative) or resolve_rig_file(bench["rig"])
    if found is None:
        raise RigFileError("no such bench rig file", file=str(path), key="bench.rig")
    return found


def _parse_sections(raw: Mapping, file: str):
    read = parse_sections(raw, SERVO_SCHEMA, file, unknown=_unknown, fields=_ENTRY_FIELDS,
                          example='{ value = "80 Hz", source = "..." }')
    return read.values, read.sources, read.texts, read.fitted


def _unknown(dotted: str) -> str:
    keys = [f"{s}.{k}" for s, specs in SERVO_SCHEMA.items() for k in specs]
    return (f"unknown servo-valve rig parameter{did_you_mean(dotted, keys)} "
            "(keys: hilqual.servovalve.SERVO_SCHEMA)")


def _check_substep(values, bench, file: str) -> None:
    step, sub = bench["timing.controller_step"], values["numerics"]["plant_substep"]
    ratio = step / sub
    if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        raise RigFileError(f"does not divide the bench's controller step ({step * 1e3:g} ms) "
                           "into a whole number of sub-steps", file=file,
                           key="numerics.plant_substep")


def _build(name, file, meta, values, sources, texts, fitted, bench) -> ServoRig:
    _check_substep(values, bench, file)
    canonical = {"own": values, "bench": bench.sha256}
    digest = hashlib.sha256(json.dumps(canonical, sort_keys=True).encode()).hexdigest()
    frozen = MappingProxyType({s: MappingProxyType(dict(t)) for s, t in values.items()})
    return ServoRig(name=name, file=file, meta=MappingProxyType(dict(meta)), values=frozen,
                    sources=MappingProxyType(dict(sources)), texts=MappingProxyType(dict(texts)),
                    fitted_to=MappingProxyType(dict(fitted)), bench=bench, sha256=digest)
