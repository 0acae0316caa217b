"""The envelope map's spec and its grid: virtual mass by natural frequency, mean valve flow.

A spec (``experiments/envelope/cylinder-envelope.toml``) names a template experiment (an
infinite cylinder in pressure-to-flow causality), the rigs, the grid and the qualification
rule.  Each grid point sets the template's mass, friction and valve command through the
catalogue's own overrides, from closed forms:

- mass from the natural frequency of the emulated mass on the oil of the two port hoses,
  ``f_n = sqrt(k/M)/2 pi`` with ``k = beta (A_rod^2 + A_cap^2)/V``
  (:func:`hilqual.environments.feasibility.emulation_figures`, ``oil_column_frequency_hz``);
- viscous friction for the spec's damping ratio of that mode, ``k_f = 2 zeta sqrt(k M)``;
- the valve command whose compensated meter-in flow is the mean flow (the PVG's opening law,
  :func:`hilqual.rig.physics.spool_opening`: flow = nominal x opening; thesis p. 84, R14);
- the steady rod pressure the environment then asks, ``k_f Q / A_rod^2`` (the friction force
  on the rod-side annulus): above ``load_pressure_limit`` no rig on this bench can hold it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from hilqual._toml import read_toml
from hilqual.errors import InputError
from hilqual.units import quantity_problem

__all__ = ["EnvelopeSpec", "GridPoint", "load_envelope_spec", "grid_points", "mass_for_frequency",
           "friction_for_damping", "valve_command_for_flow", "load_pressure", "oil_stiffness"]


def _quantity(unit: str):
    def parse(value: Any) -> float:
        si, problem = quantity_problem(value, unit)
        if problem is not None:
            raise ValueError(problem)
        return si
    return parse


class _Valve(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    ramp_start: float
    ramp_stop: float
    step_on: float
    step_off: float
    step_time: float = 0.02  # [s] how long the 1 l/min step takes (a near-step)

    _times = field_validator("ramp_start", "ramp_stop", "step_on", "step_off", "step_time",
                             mode="before")(classmethod(lambda cls, v: _quantity("s")(v)))


class EnvelopeSpec(BaseModel):
    """A validated spec (SI inside; the file's wording is in ``source``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    title: str
    experiment: str
    rigs: tuple[str, ...] = Field(min_length=1)
    natural_frequency: tuple[float, ...] = Field(min_length=1)
    mean_flow: tuple[float, ...] = Field(min_length=1)
    flow_step: float
    damping_ratio: float = Field(gt=0.0, le=2.0)
    valve: _Valve
    seeds: tuple[int, ...] = (0,)
    nrmse_limit_pct: float = Field(gt=0.0)
    tracking_metrics: tuple[str, ...] = Field(min_length=1)
    load_pressure_limit: float
    source: str = "<mapping>"

    _hz = field_validator("natural_frequency", mode="before")(
        classmethod(lambda cls, v: tuple(_quantity("Hz")(x) for x in v)))
    _flows = field_validator("mean_flow", mode="before")(
        classmethod(lambda cls, v: tuple(_quantity("m^3/s")(x) for x in v)))
    _step = field_validator("flow_step", mode="before")(classmethod(lambda cls, v: _quantity("m^3/s")(v)))
    _limit = field_validator("load_pressure_limit", mode="before")(
        classmethod(lambda cls, v: _quantity("Pa")(v)))

    @field_validator("natural_frequency")
    @classmethod
    def _positive(cls, value):
        if any(f <= 0 for f in value):
            raise ValueError("natural frequencies must be > 0 Hz")
        return value

    @field_validator("mean_flow")
    @classmethod
    def _non_negative(cls, value):
        if any(q < 0 for q in value):
            raise ValueError("mean flows must be >= 0 (into the rod side)")
        return value

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, value):
        if any(s < 0 for s in value) or len(set(value)) != len(value):
            raise ValueError("seeds must be distinct non-negative integers")
        return value

    def experiment_path(self) -> Path:
        base = Path(self.source).parent if self.source != "<mapping>" else Path.cwd()
        return (base / self.experiment).resolve()


def load_envelope_spec(path: str | Path) -> EnvelopeSpec:
    """Read and validate an envelope spec; any problem is an InputError naming file and key."""
    raw = read_toml(path, what="envelope spec")
    try:
        spec = EnvelopeSpec.model_validate({**raw, "source": str(path)})
    except ValidationError as exc:
        error = exc.errors()[0]
        key = ".".join(str(p) for p in error["loc"]) or "spec"
        raise InputError(error["msg"].removeprefix("Value error, "), file=str(path), key=key) from None
    if not spec.experiment_path().is_file():
        raise InputError("no such experiment file (relative to the spec)", file=str(path),
                         key="experiment")
    valve = spec.valve
    if not valve.ramp_start < valve.ramp_stop <= valve.step_on < valve.step_off:
        raise InputError("needs ramp_start < ramp_stop <= step_on < step_off", file=str(path),
                         key="valve")
    return spec


def oil_stiffness(area_rod: float, area_cap: float, bulk_modulus: float, volume: float) -> float:
    """Stiffness of the emulated piston on the oil of both port hoses [N/m]:
    ``beta (A_rod^2 + A_cap^2) / V`` (areas [m^2], bulk modulus [Pa], one hose's volume
    [m^3]; hilqual.environments.feasibility)."""
    return bulk_modulus * (area_rod**2 + area_cap**2) / volume


def mass_for_frequency(natural_frequency: float, stiffness: float) -> float:
    """Virtual mass [kg] whose oil-column mode is at ``natural_frequency`` [Hz] on
    ``stiffness`` [N/m]: ``k / (2 pi f)^2``."""
    return stiffness / (2.0 * math.pi * natural_frequency) ** 2


def friction_for_damping(damping_ratio: float, stiffness: float, mass: float) -> float:
    """Viscous friction [N*s/m] giving the oil-column mode the damping ratio [-]:
    ``2 zeta sqrt(k M)`` (stiffness [N/m], mass [kg])."""
    return 2.0 * damping_ratio * math.sqrt(stiffness * mass)


def valve_command_for_flow(flow: float, valve) -> float:
    """PVG command [V] whose compensated meter-in flow into the rod side is ``flow`` [m^3/s].

    Inverts the opening law of :func:`hilqual.rig.physics.spool_opening` (flow = nominal
    flow x opening, opening ``((|s| - s_0)/(1 - s_0))^n``, ``s = (6 - u)/3``): 0 gives the
    edge of the deadband (5.5 V, R14), the nominal flow 3 V.  ``valve``: the bench's
    ``valve`` section (SI).
    """
    s0 = valve["deadband"] / valve["full_command_offset"]
    share = min(max(flow / valve["nominal_flow"], 0.0), 1.0)
    stroke = s0 + (1.0 - s0) * share ** (1.0 / valve["opening_exponent"])
    return valve["neutral_command"] - valve["full_command_offset"] * stroke


def load_pressure(friction: float, flow: float, area_rod: float) -> float:
    """Steady rod pressure [Pa] of the infinite cylinder at ``flow`` [m^3/s] into the rod
    side: the friction force ``k_f Q / A_rod`` on the annulus ``A_rod`` [m^2]."""
    return friction * flow / area_rod**2


@dataclass(frozen=True)
class GridPoint:
    """One point of the map: its indices, environment and stimulus (SI)."""

    index: int
    i_frequency: int
    i_flow: int
    natural_frequency_hz: float
    mass_kg: float
    friction_n_s_m: float
    mean_flow_m3_s: float
    commands_v: tuple[float, float]
    load_pressure_pa: float

    def overrides(self, valve) -> dict:
        """The template's overrides (catalogue dotted keys, unit strings)."""
        v0, v1 = (round(c, 6) for c in self.commands_v)
        points = [["0 s", 6.0], [f"{valve.ramp_start:g} s", 6.0], [f"{valve.ramp_stop:g} s", v0],
                  [f"{valve.step_on:g} s", v0], [f"{valve.step_on + valve.step_time:g} s", v1],
                  [f"{valve.step_off:g} s", v1], [f"{valve.step_off + valve.step_time:g} s", v0]]
        return {"environment.mass": f"{self.mass_kg:.9g} kg",
                "environment.viscous_friction": f"{self.friction_n_s_m:.9g} N*s/m",
                "valve.command.points": points}


def grid_points(spec: EnvelopeSpec, bench, environment) -> list[GridPoint]:
    """Every (natural frequency, mean flow) point, frequencies outer.

    ``bench``: the rig file of the shared bench (hose, valve); ``environment``: the template's
    environment built on it (its areas).
    """
    area_rod, area_cap = environment.area_rod_m2, environment.values["area_cap"]
    k = oil_stiffness(area_rod, area_cap, bench["hose.bulk_modulus"], bench["hose.volume"])
    valve = bench.section("valve")
    out = []
    for i, f in enumerate(spec.natural_frequency):
        mass = mass_for_frequency(f, k)
        friction = friction_for_damping(spec.damping_ratio, k, mass)
        for j, q in enumerate(spec.mean_flow):
            commands = (valve_command_for_flow(q, valve),
                        valve_command_for_flow(q + spec.flow_step, valve))
            out.append(GridPoint(len(out), i, j, f, mass, friction, q, commands,
                                 load_pressure(friction, q + spec.flow_step, area_rod)))
    return out
