"""Sweep specs: which experiment, which parameters as distributions or grids, how many samples.

A sweep spec is a TOML file (``experiments/sweeps/*.toml``, documented in
``experiments/sweeps/README.md``)::

    experiment = "C3-pressure-to-flow-30000lb"   # an id of the catalogue, or a path
    samples = 1000                                # Monte Carlo draws (per grid point)
    seed = 0

    [parameters]
    "rig.hose.bulk_modulus" = { dist = "lognormal", median = 0.9e9, sigma = 0.3,
                                low = 0.4e9, high = 1.4e9, unit = "Pa" }
    "setup.oil_temperature" = { dist = "uniform", low = 25, high = 43, unit = "degC" }
    "environment.mass"      = { grid = ["1000 lb", "30000 lb"] }

    [[criteria]]                                  # optional, besides the experiment's own
    metric = "speed_tracking_nrmse_a_pct"
    band = { at_most = 5.0 }

``tables = "nominal"`` (default) runs every sample with the controller tables calibrated
once on the nominal rig — an uncertain rig as a lab has it; ``"per_sample"`` calibrates
each sample's rig (~1 s each, cached by rig hash) — a design sweep, where each candidate
rig would get its own calibration.  ``vary_noise_seed = true`` (default) gives each sample
its own sensor noise.

Keys beginning ``rig.`` address the rig file (dotted keys of
:data:`hilqual.rig.RIG_SCHEMA`); any other key addresses the experiment file, as ``--set``
does.  Distribution numbers are in ``unit``; a sample is passed on as the string
``"<value> <unit>"``.  Every problem is an :class:`~hilqual.errors.InputError` naming the file
and the key (the command line exits 2 before anything is written).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import (BaseModel, ConfigDict, Discriminator, Field, Tag, ValidationError,
                      field_validator, model_validator)

from hilqual._spec import at_least_one
from hilqual._toml import read_toml
from hilqual.errors import InputError
from hilqual.limits import MAX_SEED, MAX_SWEEP_SAMPLES

__all__ = ["Uniform", "Normal", "LogNormal", "Grid", "Distribution", "CriterionSpec", "SweepSpec",
           "load_sweep_spec", "parse_sweep_spec", "PARAMETER_EXAMPLE"]

PARAMETER_EXAMPLE = ('"rig.hose.bulk_modulus" = { dist = "uniform", low = 0.4e9, high = 1.4e9, '
                     'unit = "Pa" } | { dist = "normal", mean = 0.25, std = 0.1, low = 0.1, '
                     'high = 0.5, unit = "N*m" } | { dist = "lognormal", median = 5e-4, '
                     'sigma = 0.5, unit = "N*m*s/rad" } | { grid = ["1000 lb", "30000 lb"] }')


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _finite(name: str, value: float | None) -> None:
    if value is not None and not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value}")


class _Bounded(_Model):
    """Optional truncation bounds ``low`` ≤ x ≤ ``high`` (in ``unit``)."""

    unit: str = "dimensionless"
    low: float | None = None
    high: float | None = None

    def _check_bounds(self) -> None:
        _finite("low", self.low)
        _finite("high", self.high)
        if self.low is not None and self.high is not None and not self.low < self.high:
            raise ValueError(f"impossible bounds: low {self.low:g} must be below high "
                             f"{self.high:g}")


class Uniform(_Bounded):
    """Uniform on [``low``, ``high``) (both required)."""

    dist: Literal["uniform"]
    low: float
    high: float

    @model_validator(mode="after")
    def _valid(self):
        self._check_bounds()
        return self


class Normal(_Bounded):
    """Normal(``mean``, ``std``), truncated to [``low``, ``high``] when given."""

    dist: Literal["normal"]
    mean: float
    std: float

    @model_validator(mode="after")
    def _valid(self):
        self._check_bounds()
        _finite("mean", self.mean)
        if not self.std > 0 or not math.isfinite(self.std):
            raise ValueError(f"std must be a positive number, got {self.std:g}")
        low = -math.inf if self.low is None else self.low
        high = math.inf if self.high is None else self.high
        if (low - self.mean) / self.std > 8 or (self.mean - high) / self.std > 8:
            raise ValueError(f"impossible bounds: [{low:g}, {high:g}] lies more than 8 std "
                             f"from the mean {self.mean:g} (no probability left)")
        return self


class LogNormal(_Bounded):
    """exp(Normal(ln ``median``, ``sigma``)), truncated to [``low``, ``high``] when given.

    ``sigma`` is the standard deviation of ln x (0.3 ≈ ±30 %); ``median`` > 0.
    """

    dist: Literal["lognormal"]
    median: float
    sigma: float

    @model_validator(mode="after")
    def _valid(self):
        self._check_bounds()
        if not self.median > 0 or not math.isfinite(self.median):
            raise ValueError(f"median must be a positive number, got {self.median:g}")
        if not self.sigma > 0 or not math.isfinite(self.sigma):
            raise ValueError(f"sigma (std of ln x) must be a positive number, got {self.sigma:g}")
        if self.high is not None and self.high <= 0:
            raise ValueError(f"impossible bounds: a log-normal is positive, high is {self.high:g}")
        mu = math.log(self.median)
        low = -math.inf if self.low is None or self.low <= 0 else math.log(self.low)
        high = math.inf if self.high is None else math.log(self.high)
        if (low - mu) / self.sigma > 8 or (mu - high) / self.sigma > 8:
            raise ValueError(f"impossible bounds: [{self.low}, {self.high}] lies more than 8 "
                             f"sigma from the median {self.median:g} (no probability left)")
        return self


class Grid(_Model):
    """The listed values, each once per grid point (quantity strings or numbers)."""

    grid: tuple[Union[str, float, int, bool], ...]

    @model_validator(mode="after")
    def _valid(self):
        if not self.grid:
            raise ValueError("a grid needs at least one value")
        return self


def _tag(value: Any) -> str:
    if isinstance(value, Grid):
        return "grid"
    if isinstance(value, _Bounded):
        return value.dist
    if isinstance(value, dict):
        if "grid" in value:
            return "grid"
        return str(value.get("dist", "missing"))
    return "invalid"


Distribution = Annotated[
    Union[Annotated[Uniform, Tag("uniform")], Annotated[Normal, Tag("normal")],
          Annotated[LogNormal, Tag("lognormal")], Annotated[Grid, Tag("grid")]],
    Discriminator(_tag, custom_error_type="distribution",
                  custom_error_message="a parameter is a table with dist = \"uniform\" | "
                                       "\"normal\" | \"lognormal\", or grid = [...]"),
]


class CriterionSpec(_Model):
    """An extra criterion of the sweep: ``metric`` inside ``band`` (figures.toml band forms)."""

    metric: str
    band: dict
    name: str = ""
    kind: Literal["fidelity", "requirement"] = "requirement"

    @field_validator("band")
    @classmethod
    def _finite_band(cls, value: dict) -> dict:
        for key, number in value.items():
            for x in number if isinstance(number, list) else [number]:
                if isinstance(x, float) and not math.isfinite(x):
                    raise ValueError(f"band {key} = {x}: every number of a band must be finite")
        return value


class SweepSpec(_Model):
    """A validated sweep spec (see the module docstring)."""

    experiment: str
    samples: Annotated[int, at_least_one("samples must be at least 1, got {value} (zero samples: "
                                         "nothing to sweep)"), Field(le=MAX_SWEEP_SAMPLES)] = 1
    seed: int = Field(default=0, ge=0, le=MAX_SEED)
    #: ``--seed N``: added to the spec's ``seed`` (already in ``seed``) and to the experiment's
    #: own seed (the noise seed when ``vary_noise_seed = false``), as ``run --seed`` adds it
    seed_offset: int = Field(default=0, ge=0)
    vary_noise_seed: bool = True
    tables: Literal["nominal", "per_sample"] = "nominal"
    parameters: dict[str, Distribution] = Field(default_factory=dict)
    criteria: tuple[CriterionSpec, ...] = ()
    title: str = ""
    notes: str = ""
    source: str = Field(default="<mapping>", exclude=True)

    @property
    def random_keys(self) -> tuple[str, ...]:
        return tuple(k for k, d in self.parameters.items() if not isinstance(d, Grid))

    @property
    def grid_keys(self) -> tuple[str, ...]:
        return tuple(k for k, d in self.parameters.items() if isinstance(d, Grid))

    @property
    def grid_size(self) -> int:
        return math.prod(len(self.parameters[k].grid) for k in self.grid_keys)

    @property
    def total_samples(self) -> int:
        """Grid points × Monte Carlo samples per point."""
        return self.grid_size * self.samples


def _key_of(loc: tuple) -> str:
    parts = [str(p) for p in loc if not str(p) in ("uniform", "normal", "lognormal", "grid")]
    return ".".join(parts) if parts else ""


def parse_sweep_spec(data: dict, *, file: str = "<mapping>") -> SweepSpec:
    """Validate a parsed sweep spec mapping; InputError naming the key on any problem."""
    try:
        return SweepSpec.model_validate({**data, "source": file})
    except ValidationError as exc:
        error = exc.errors()[0]
        key = _key_of(error["loc"])
        message = error["msg"].removeprefix("Value error, ")
        if error["type"] in ("missing", "extra_forbidden", "distribution", "literal_error") \
                and key.startswith("parameters"):
            message += f". Example: {PARAMETER_EXAMPLE}"
        raise InputError(message, file=file, key=key or None) from None


def load_sweep_spec(path: str | Path, *, samples: int | None = None,
                    seed: int | None = None) -> SweepSpec:
    """Read and validate a sweep spec TOML file.

    ``samples`` replaces the file's; ``seed`` (``--seed N``) is *added* to the file's ``seed``
    and to the experiment's own seed, the one meaning ``--seed`` has in ``run`` and
    ``run-suite`` (``--seed 0`` reproduces the files' own numbers).
    """
    path = Path(path)
    data = read_toml(path, what="sweep spec", error=InputError)
    if samples is not None:
        data["samples"] = samples
    if seed is not None:
        own = data.get("seed", 0)
        if isinstance(own, int) and not isinstance(own, bool):
            data["seed"] = own + seed
        data["seed_offset"] = seed
    return parse_sweep_spec(data, file=str(path))
