"""Rig files: every parameter of the simulated rig, with its unit and its source.

A rig file (``reference_data/rigs/*.toml``) has one table per part of the rig.  Each
parameter is written either as ``key = { value = "19.5 N*m", source = "appendix p. 101" }``
or, for a quick what-if, as a bare quantity string ``key = "19.5 N*m"``.  Values are parsed
once, here, into SI floats (PyBaMM-style parameter sets named after their source).  Unknown sections or keys, values without a unit, values of the wrong
dimension and values out of range are :class:`~hilqual.errors.RigFileError` naming the file
and the dotted key; nothing runs.

The schema below is the single list of rig parameters: section -> key ->
:class:`~hilqual.rigfile.ParameterSpec` (unit, bounds, meaning).  The unit is the SI unit the
value is converted to; bounds are a half-open interval ``(low, high)`` with ``None`` for
unbounded (scipy ``find_peaks`` style).  The file is read by :mod:`hilqual.rigfile`, the
reader every rig type shares.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

from hilqual._toml import read_toml
from hilqual.errors import RigFileError
from hilqual.rigfile import (FRACTION, NON_NEGATIVE, POSITIVE, ParameterSpec, did_you_mean,
                             parse_sections, parse_value)
from hilqual.uncertain import Uncertain, parse_uncertain

__all__ = ["RigParameters", "load_rig", "rig_from_mapping", "RIG_SCHEMA", "default_rig_path",
           "split_overrides", "parse_overrides"]

_POS, _NONNEG, _FRACTION = POSITIVE, NON_NEGATIVE, FRACTION
_s = ParameterSpec

#: section -> key -> spec.  Units are the SI units each value is stored in.
RIG_SCHEMA: dict[str, dict[str, ParameterSpec]] = {
    "timing": {
        "controller_step": _s("s", _POS, "controller and environment step (thesis p. 57: 1 ms)"),
        "plant_substep": _s("s", _POS, "plant integration sub-step; must divide the controller step"),
    },
    "amplifier": {
        "clock_period": _s("s", _POS, "amplifier / Profibus cycle (p. 57: 4 ms)"),
        "command_latency": _s("s", _NONNEG, "command received -> torque applied (p. 57: 4 ms)"),
        "speed_latency": _s("s", _NONNEG, "speed measured -> reported to the controller (p. 57: 4 ms)"),
        "speed_sample_offset": _s("s", _NONNEG, "encoder sample instant after the torque update"),
        "speed_resolution": _s("rad/s", _POS, "quantum of the digitally reported speed"),
        "torque_limit": _s("N*m", _POS, "available torque (appendix: 19.5 N*m nominal)"),
        "torque_time_constant": _s("s", _NONNEG, "current-loop lag of the torque once applied"),
    },
    "motor": {
        "rotor_inertia": _s("kg*m^2", _POS, "electric motor rotor inertia"),
        "coupling_inertia": _s("kg*m^2", _NONNEG, "shaft coupling inertia"),
        "nominal_speed": _s("rad/s", _POS, "normalized speed 1.0"),
    },
    "gear_motor": {
        "displacement": _s("m^3/rad", _POS, "k_d: flow per shaft speed, torque per pressure"),
        "inertia": _s("kg*m^2", _NONNEG, "gear motor inertia"),
        "tooth_count": _s("dimensionless", (1.0, 100.0), "teeth per gear: ripple period in shaft angle"),
        "displacement_ripple": _s("dimensionless", _FRACTION, "peak-to-peak displacement ripple / mean"),
        "leakage_coefficient": _s("m^3/(s*Pa)", _NONNEG, "laminar leakage at the reference temperature"),
        "leakage_ripple": _s("dimensionless", _NONNEG, "extra leakage at the worst tooth-mesh position / mean"),
        "leakage_ripple_sharpness": _s("dimensionless", (1.0, 200.0), "exponent: how narrow the leaky mesh window is"),
        "once_per_rev_leakage": _s("dimensionless", _FRACTION, "once-per-revolution leakage variation / mean (eccentric tip clearance)"),
        "coulomb_torque": _s("N*m", _NONNEG, "pressure-independent Coulomb friction (motor + gear motor)"),
        "pressure_friction": _s("dimensionless", _FRACTION, "Coulomb friction per ideal torque k_d*p"),
        "breakaway_ratio": _s("dimensionless", (1.0, 10.0), "static / Coulomb friction"),
        "stribeck_speed": _s("rad/s", _POS, "speed over which static friction decays to Coulomb"),
        "viscous_friction": _s("N*m*s/rad", _NONNEG, "viscous friction at the reference temperature"),
        "stick_speed": _s("rad/s", _POS, "Karnopp stick band"),
        "initial_angle": _s("rad", (None, None), "shaft angle at t = 0"),
    },
    "hose": {
        "volume": _s("m^3", _POS, "oil volume between valve port and motor, per port"),
        "bulk_modulus": _s("Pa", _POS, "effective bulk modulus (oil, hose wall, air) at high pressure"),
        "air_pressure": _s("Pa", _POS, "absolute pressure scale below which entrained air softens the oil"),
        "line_laminar_resistance": _s("Pa*s/m^3", _NONNEG, "laminar line loss sensor->motor at reference temperature"),
        "line_turbulent_coefficient": _s("Pa*s^2/m^6", _NONNEG, "turbulent line loss dp = K*Q*|Q|"),
    },
    "oil": {
        "density": _s("kg/m^3", _POS, "oil density"),
        "reference_temperature": _s("degC", (-40.0, 150.0), "temperature of the viscosity-dependent coefficients"),
        "viscosity_temperature_coefficient": _s("1/K", _NONNEG, "d ln(viscosity) / dT, negated"),
        "vapour_pressure": _s("Pa", _POS, "absolute vapour / gas release pressure: the floor"),
        "atmospheric_pressure": _s("Pa", _POS, "absolute pressure of gauge zero"),
    },
    "valve": {
        "neutral_command": _s("V", _POS, "command of the closed spool (PVG 32: 6 V)"),
        "full_command_offset": _s("V", _POS, "command offset to full stroke (3 V: 3 or 9)"),
        "deadband": _s("V", _NONNEG, "command offset before flow starts (rig valve: 0.5 V)"),
        "opening_exponent": _s("dimensionless", (0.0, 4.0), "progression of the metering edges beyond the deadband"),
        "spool_time_constant": _s("s", _POS, "PVES closed-loop spool position lag"),
        "full_stroke_time": _s("s", _POS, "PVES reaction time neutral -> full stroke (rate limit)"),
        "nominal_flow": _s("m^3/s", _POS, "meter-in flow at full stroke"),
        "compensator_pressure": _s("Pa", _POS, "pressure drop the compensator holds across the meter-in edge"),
        "compensator_time_constant": _s("s", _POS, "lag of the section compensator spool"),
        "meter_out_pressure_drop": _s("Pa", _POS, "meter-out drop at nominal flow and full stroke"),
        "standby_pressure": _s("Pa", _POS, "open-centre inlet: P gallery above load-sensing pressure"),
        "bypass_gain": _s("m^3/(s*Pa)", _POS, "open-centre bypass flow per pressure above standby"),
        "port_relief_pressure": _s("Pa", _POS, "work-port shock valve cracking pressure"),
        "relief_gain": _s("m^3/(s*Pa)", _POS, "relief flow per pressure above cracking"),
        "transition_pressure": _s("Pa", _POS, "laminar/turbulent transition of the orifices"),
    },
    "supply": {
        "source_pressure": _s("Pa", _POS, "constant-pressure source upstream of the Moog valve"),
        "flow_reference": _s("m^3/s", _POS, "regulated supply flow (p. 59: 6 GPM)"),
        "moog_rated_flow": _s("m^3/s", _POS, "Moog valve rated flow"),
        "moog_rated_pressure_drop": _s("Pa", _POS, "pressure drop of the rated flow"),
        "moog_natural_frequency": _s("Hz", _POS, "Moog spool natural frequency"),
        "moog_damping": _s("dimensionless", _POS, "Moog spool damping ratio"),
        "volume_upstream": _s("m^3", _POS, "volume between Moog valve and orifice meter"),
        "volume_gallery": _s("m^3", _POS, "volume between orifice meter and the valve P gallery"),
        "orifice_pressure_drop": _s("Pa", _POS, "orifice meter drop at the reference flow (R16)"),
        "turbine_time_constant": _s("s", _POS, "turbine flow meter lag (p. 59: ~50 ms)"),
    },
    "sensors": {
        "pressure_full_scale": _s("Pa", _POS, "transducer range 0..full scale"),
        "pressure_noise": _s("dimensionless", _FRACTION, "broadband noise std / full scale"),
        "line_24hz": _s("dimensionless", _FRACTION, "amplitude of the 24 Hz line / full scale (Fig. 16)"),
        "line_75hz": _s("dimensionless", _FRACTION, "amplitude of the 75 Hz line / full scale (Fig. 16)"),
        "drift_noise": _s("dimensionless", _FRACTION, "low-frequency noise std / full scale (Fig. 17)"),
        "rc_cutoff": _s("Hz", _POS, "anti-alias RC filter (p. 24: ~220 Hz)"),
        "adc_resolution": _s("Pa", _POS, "quantum of the sampled pressure"),
        "temperature_resolution": _s("K", _POS, "quantum of the oil temperature reading"),
    },
    "thermal": {
        "heat_capacity": _s("J/K", _POS, "lumped heat capacity of the oil and metal"),
        "cooling_conductance": _s("W/K", _NONNEG, "heat loss to ambient per kelvin"),
        "ambient_temperature": _s("degC", (-40.0, 80.0), "ambient temperature"),
        "initial_temperature": _s("degC", (-40.0, 150.0), "oil temperature at t = 0"),
    },
    "speed_controller": {
        "kp": _s("N*m*s/rad", _NONNEG, "proportional gain"),
        "ki": _s("N*m/rad", _NONNEG, "integral gain"),
        "kd": _s("N*m*s^2/rad", _NONNEG, "derivative gain"),
        "derivative_cutoff": _s("Hz", _POS, "first-order derivative filter (p. 54: 50 Hz)"),
        "leakage_compensation": _s("dimensionless", _FRACTION, "1 on, 0 off (Fig. 33)"),
    },
    "pressure_controller": {
        "p1_kp": _s("N*m/Pa", _NONNEG, "P1 (PID only, Fig. 14) proportional gain"),
        "p1_ki": _s("N*m/(Pa*s)", _NONNEG, "P1 integral gain"),
        "p1_kd": _s("N*m*s/Pa", _NONNEG, "P1 derivative gain"),
        "p2_kd": _s("N*m*s/Pa", _NONNEG, "P2 (lookup + D, Fig. 15) derivative gain"),
        "p3_kp": _s("N*m/Pa", _NONNEG, "P3 (final, Fig. 23) proportional gain"),
        "p3_kd": _s("N*m*s/Pa", _NONNEG, "P3 derivative gain"),
        "derivative_cutoff": _s("Hz", _POS, "first-order Butterworth on pressure (p. 36: 40 Hz)"),
        "low_speed_threshold": _s("rad/s", _POS, "below it the low-speed compensation acts (Fig. 21)"),
        "pulse_threshold": _s("Pa/s", _POS, "pressure rate that triggers a pulse (Fig. 31)"),
        "pulse_torque": _s("N*m", _NONNEG, "negative torque of a pulse"),
        "pulse_duration": _s("s", _POS, "duration of a pulse"),
    },
    "flow_controller": {
        "kp": _s("s/m^3", _NONNEG, "Moog command per orifice-meter flow error"),
        "ki": _s("1/m^3", _NONNEG, "Moog command per integrated turbine-meter flow error"),
        "orifice_correction_rate": _s("1/s", _NONNEG, "rate at which the orifice estimate follows the turbine meter"),
    },
}

_TEXT_KEYS = {"meta": {"name", "description", "citation"}}


@dataclass(frozen=True)
class RigParameters:
    """A validated, frozen rig: SI values by section and key, with their sources.

    Attributes
    ----------
    name : str
        Rig name (``meta.name``).
    values : Mapping[str, Mapping[str, float]]
        section -> key -> value in the SI unit of :data:`RIG_SCHEMA`.
    sources : Mapping[str, str]
        dotted key -> source as written in the file ("appendix p. 101", "calibrated: ...").
    texts : Mapping[str, str]
        dotted key -> the value as written (for reports).
    file : str
        The file it was loaded from ("<mapping>" otherwise).
    sha256 : str
        Hash of the canonical SI values: a changed rig recalibrates.
    fitted_to : Mapping[str, tuple[str, ...]]
        dotted key -> the figure ids a value was chosen with (``fitted_to = ["S1", "S3"]``
        next to the value): those figures' verdicts are *fitted*, not predicted.
    uncertain : Mapping[str, hilqual.uncertain.Uncertain]
        dotted key -> the declared range (``uncertain = {...}``): what ``hilqual identify`` may move.
    """

    name: str
    values: Mapping[str, Mapping[str, float]]
    sources: Mapping[str, str]
    texts: Mapping[str, str]
    file: str
    meta: Mapping[str, str] = field(default_factory=dict)
    sha256: str = ""
    fitted_to: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    uncertain: Mapping[str, Uncertain] = field(default_factory=dict)

    def fitted_figures(self) -> dict[str, tuple[str, ...]]:
        """figure id -> the dotted keys of the values chosen with it."""
        out: dict[str, list[str]] = {}
        for key, figures in self.fitted_to.items():
            for figure in figures:
                out.setdefault(figure, []).append(key)
        return {figure: tuple(keys) for figure, keys in out.items()}

    def __getitem__(self, dotted_key: str) -> float:
        section, _, key = dotted_key.partition(".")
        return self.values[section][key]

    def section(self, name: str) -> Mapping[str, float]:
        return self.values[name]

    def with_overrides(self, overrides: Mapping[str, Any]) -> "RigParameters":
        """A new rig with some values replaced (``{"motor.rotor_inertia": "0.02 kg*m^2"}``).

        Only the replaced values are parsed and checked (unit, dimension, bounds), then the
        cross-parameter checks run on the whole rig: the result equals loading the file with
        those values (tested), without parsing ~90 values again (a sweep or an
        identification does this once per sample).  An overridden value loses its
        ``fitted_to`` and ``uncertain`` (it is no longer the value chosen with those figures).
        """
        if not overrides:
            return self
        return self.with_parsed(overrides, parse_overrides(overrides, self.file))

    def with_parsed(self, overrides: Mapping[str, Any],
                    parsed: Mapping[str, float]) -> "RigParameters":
        """:meth:`with_overrides` with the values already parsed: ``parsed`` is
        :func:`parse_overrides` of ``overrides`` (what a caller applying the same texts to
        many rigs parses once).  Sections without a replaced value are shared with this rig.
        """
        changed: dict[str, dict[str, float]] = {}
        for dotted, value in parsed.items():
            section, _, key = dotted.partition(".")
            table = changed.get(section)
            if table is None:
                table = changed[section] = self.values[section].copy()  # a dict: its proxy's
            table[key] = value
        values = {section: changed.get(section, table) for section, table in self.values.items()}
        texts, sources, fitted = self.texts.copy(), self.sources.copy(), self.fitted_to.copy()
        for dotted, text in overrides.items():
            texts[dotted] = str(text)
            was = self.sources.get(dotted, "")
            sources[dotted] = f"override (was: {was})" if was else "override"
            fitted.pop(dotted, None)
        _check_consistency(values, self.file)
        fragments = {section: _section_json(table) if section in changed else
                     self._section_fragments()[section] for section, table in values.items()}
        frozen = {section: MappingProxyType(changed[section]) if section in changed else table
                  for section, table in values.items()}
        return _frozen_rig(frozen, sources, texts, fitted, file=self.file, meta=self.meta,
                           name=self.name, fragments=fragments,
                           uncertain={k: v for k, v in self.uncertain.items() if k not in overrides})

    def _section_fragments(self) -> dict[str, str]:
        """section -> its values as :data:`json.dumps` (sorted keys) writes them in the hash's
        text, kept with the rig (its values are frozen)."""
        fragments = self.__dict__.get("_fragments")
        if fragments is None:
            fragments = {section: _section_json(table) for section, table in self.values.items()}
            object.__setattr__(self, "_fragments", fragments)
        return fragments


def parse_overrides(overrides: Mapping[str, Any], file: str) -> dict[str, float]:
    """dotted key -> the SI value of its text (unit, dimension, bounds checked); a key that
    names no rig parameter or a bad value is a :class:`RigFileError` naming ``file``."""
    parsed = {}
    for dotted, text in overrides.items():
        section, _, key = dotted.partition(".")
        if section not in RIG_SCHEMA or key not in RIG_SCHEMA[section]:
            raise RigFileError(_unknown_parameter(dotted), file=file, key=dotted)
        parsed[dotted] = parse_value(text, RIG_SCHEMA[section][key], file, dotted)
    return parsed


def default_rig_path() -> Path:
    """The thesis rig file shipped with hilqual (``reference_data/rigs/gatech-2005.toml``)."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        candidate = parent / "reference_data" / "rigs" / "gatech-2005.toml"
        if candidate.is_file():
            return candidate
    raise RigFileError("the default rig file reference_data/rigs/gatech-2005.toml was not found")


def load_rig(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> RigParameters:
    """Load and validate a rig file.

    Parameters
    ----------
    path : str or Path, optional
        A rig file, or a rig name in ``reference_data/rigs/``; default the thesis rig.
    overrides : mapping, optional
        Dotted key -> quantity string, applied before validation (``--set``).
    """
    path = _resolve_rig_path(path)
    raw = read_toml(path, what="rig file", error=RigFileError)
    if overrides:
        _apply_overrides(raw, overrides, str(path))
    return rig_from_mapping(raw, file=str(path))


def _resolve_rig_path(path: str | Path | None) -> Path:
    if path is None:
        return default_rig_path()
    candidate = Path(path)
    if candidate.is_file():
        return candidate
    named = default_rig_path().parent / f"{path}.toml"
    if named.is_file():
        return named
    raise RigFileError("no such rig file (give a path or a name in reference_data/rigs/)", file=str(path))


def _apply_overrides(raw: dict, overrides: Mapping[str, Any], file: str) -> None:
    for dotted, value in overrides.items():
        section, _, key = dotted.partition(".")
        if section not in RIG_SCHEMA or key not in RIG_SCHEMA[section]:
            raise RigFileError(_unknown_parameter(dotted), file=file, key=dotted)
        entry = raw.setdefault(section, {}).get(key)
        source = entry.get("source", "") if isinstance(entry, dict) else ""
        # an overridden value is no longer the one chosen with a figure: no fitted_to
        raw[section][key] = {"value": value, "source": f"override (was: {source})" if source else "override"}


def rig_from_mapping(raw: Mapping[str, Any], *, file: str = "<mapping>") -> RigParameters:
    """Validate a parsed rig mapping (sections of ``{value, source}`` entries)."""
    meta = {k: str(v) for k, v in dict(raw.get("meta", {})).items()}
    unknown_meta = set(meta) - _TEXT_KEYS["meta"]
    if unknown_meta:
        raise RigFileError("unknown key", file=file, key=f"meta.{sorted(unknown_meta)[0]}")
    for section in raw:
        if section != "meta" and section not in RIG_SCHEMA:
            raise RigFileError("unknown section", file=file, key=section)
    read = parse_sections(raw, RIG_SCHEMA, file, unknown=_unknown_parameter,
                          uncertain=lambda entry, value, spec, dotted: _uncertain(
                              entry, value, spec, file, dotted))
    _check_consistency(read.values, file)
    return _frozen_rig(read.values, read.sources, read.texts, read.fitted, file=file, meta=meta,
                       name=meta.get("name", Path(file).stem), uncertain=read.uncertain)


#: what ``json.dumps(..., sort_keys=True)`` encodes with
_SORTED_JSON = json.JSONEncoder(sort_keys=True)


def _section_json(table: Mapping[str, float]) -> str:
    return _SORTED_JSON.encode(dict(table))


@functools.cache
def _key_json(name: str) -> str:
    return json.dumps(name)


def _values_sha256(values: Mapping[str, Mapping[str, float]], fragments: Mapping[str, str]) -> str:
    """SHA-256 of ``json.dumps(values, sort_keys=True)``, the text put together from each
    section's own (``fragments``; the same characters: tested)."""
    text = ", ".join(f"{_key_json(section)}: {fragments[section]}" for section in sorted(values))
    return hashlib.sha256(f"{{{text}}}".encode()).hexdigest()


def _frozen_rig(values, sources, texts, fitted, *, file, meta, name, uncertain=None,
                fragments=None) -> RigParameters:
    """A RigParameters of validated values; its hash is of the canonical SI values
    (``fragments``: each section's JSON text, when known)."""
    if fragments is None:
        fragments = {section: _section_json(table) for section, table in values.items()}
    frozen = MappingProxyType({s: v if isinstance(v, MappingProxyType) else MappingProxyType(v)
                               for s, v in values.items()})
    rig = RigParameters(name=name, values=frozen, sources=MappingProxyType(sources),
                        texts=MappingProxyType(texts), file=file, meta=MappingProxyType(dict(meta)),
                        sha256=_values_sha256(values, fragments),
                        fitted_to=MappingProxyType(fitted),
                        uncertain=MappingProxyType(dict(uncertain or {})))
    object.__setattr__(rig, "_fragments", dict(fragments))
    return rig


def _unknown_parameter(dotted: str) -> str:
    """'unknown rig parameter' with a "did you mean" and where the list of keys is."""
    keys = [f"{section}.{key}" for section, specs in RIG_SCHEMA.items() for key in specs]
    return (f"unknown rig parameter{did_you_mean(dotted, keys)} (the rig's keys: the sections "
            "and keys of reference_data/rigs/gatech-2005.toml, or hilqual.rig.RIG_SCHEMA)")


def split_overrides(pairs: Mapping[str, Any]) -> tuple[dict, dict]:
    """``--set`` pairs, sweep and identification values -> (rig overrides, experiment overrides).

    The one override rule: a key is a rig key when it starts with ``rig.`` (the prefix is
    dropped) or names a rig parameter (``amplifier.torque_limit``); otherwise it addresses
    the experiment by its dotted key (``environment.mass``, ``valve.command``).
    """
    rig_part, experiment_part = {}, {}
    for key, value in pairs.items():
        bare = key[4:] if key.startswith("rig.") else key
        section, _, name = bare.partition(".")
        if key.startswith("rig.") or name in RIG_SCHEMA.get(section, {}):
            rig_part[bare] = value
        else:
            experiment_part[key] = value
    return rig_part, experiment_part


def _uncertain(entry: Any, value: float, spec: ParameterSpec, file: str,
               dotted: str) -> Uncertain | None:
    """An entry's ``uncertain = {...}`` (None without one), each bound parsed like the value."""
    if not isinstance(entry, Mapping) or "uncertain" not in entry:
        return None
    return parse_uncertain(entry["uncertain"], value=value, file=file, key=dotted,
                           to_si=lambda text, name: parse_value(text, spec, file,
                                                       f"{dotted}.uncertain.{name}"),
                           error=RigFileError)


def _check_consistency(values: dict, file: str) -> None:
    """Cross-parameter checks: timing must tile the controller step."""
    step = values["timing"]["controller_step"]
    substeps = step / values["timing"]["plant_substep"]
    if abs(substeps - round(substeps)) > 1e-6 or round(substeps) < 1:
        raise RigFileError(
            f"does not divide the controller step ({step * 1e3:g} ms) into a whole number of sub-steps",
            file=file, key="timing.plant_substep")
    for key in ("clock_period", "command_latency", "speed_latency", "speed_sample_offset"):
        ratio = values["amplifier"][key] / step
        if abs(ratio - round(ratio)) > 1e-6:
            raise RigFileError(
                f"must be a whole number of controller steps ({step * 1e3:g} ms)", file=file, key=f"amplifier.{key}")
    if values["amplifier"]["clock_period"] < step:
        raise RigFileError("must be at least one controller step", file=file, key="amplifier.clock_period")
    neutral, offset = values["valve"]["neutral_command"], values["valve"]["full_command_offset"]
    if values["valve"]["deadband"] >= offset:
        raise RigFileError("must be smaller than valve.full_command_offset", file=file, key="valve.deadband")
    if neutral - offset <= 0:
        raise RigFileError("neutral_command - full_command_offset must be > 0 V", file=file, key="valve.neutral_command")
    if not math.isfinite(step) or step > 0.1:
        raise RigFileError("controller step must be finite and <= 0.1 s", file=file, key="timing.controller_step")
