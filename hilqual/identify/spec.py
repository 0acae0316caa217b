"""Identification specs: which declared parameters move, which figures train, which are held out.

An identification spec is a TOML file (``experiments/identify/*.toml``, documented in
``experiments/identify/README.md``)::

    title = "pressure-loop dynamics from P4 and Z2"
    training = ["P4", "Z2"]           # figure ids: their criteria make the objective
    held_out = ["Z1", "P3", "P2"]     # figure ids judged, never used (disjoint from training)
    seeds = [0]                       # noise seeds of the training runs
    budget = 200                      # evaluations the optimiser may spend
    optimiser = "cma"                 # or "differential_evolution"
    seed = 0                          # the optimiser's own random seed

    [parameters]
    "rig.hose.bulk_modulus" = {}                                  # the declared range
    "rig.valve.compensator_time_constant" = { low = "1 ms", high = "10 ms" }   # narrower
    "environment.backhoe_4410.coulomb_friction" = {}

A parameter is ``rig.<section>.<key>`` of the rig file or ``environment.<file>.<key>`` of an
environment parameter file (``reference_data/environments/<file>.toml``); it must be declared
``uncertain`` there, and a spec may only narrow its range.  Optional keys: ``rig`` (a rig file
or name; default the experiments' rig), ``figures`` (a figures file, e.g. one made from
recorded runs by ``hilqual identify --figures-from``; default the thesis's), ``catalogue``
(default the bundled ``experiments/``), ``held_out_seeds`` (default 0, 1, 2), ``sigma0`` and
``popsize`` (CMA-ES), ``[identifiability]`` (``step``, ``determined_below``).  Relative paths
are relative to the spec file.  Every problem is an :class:`~hilqual.errors.InputError` naming
the file and the key; the command line exits 2 before anything is written.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from hilqual._spec import at_least_one
from hilqual._toml import read_toml
from hilqual.errors import InputError

__all__ = ["IdentifySpec", "Bounds", "Identifiability", "load_identify_spec",
           "parse_identify_spec", "OPTIMISERS", "SPEC_EXAMPLE"]

OPTIMISERS = ("cma", "differential_evolution")
SPEC_EXAMPLE = ('training = ["P4", "Z2"], held_out = ["Z1"], budget = 200, '
                '[parameters] "rig.hose.bulk_modulus" = {} or = { low = "0.5e9 Pa", '
                'high = "1.2e9 Pa" }')
_FIGURE_ID = re.compile(r"^[A-Z][0-9]{1,2}\Z")
_KEY = re.compile(r"^(rig\.[a-z_0-9]+\.[a-z_0-9]+|environment\.[A-Za-z_0-9-]+\.[a-z_0-9]+)\Z")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Bounds(_Model):
    """A spec's range of one parameter: the declared one, or narrower (quantity strings)."""

    low: str | float | None = None
    high: str | float | None = None


class Identifiability(_Model):
    """How the identifiability at the optimum is estimated (``hilqual.identify.identifiability``).

    ``step`` is the central-difference step in the unit cube of the declared scale (0.05 = 5 %
    of the range); a parameter is *determined* when its standard error is below
    ``determined_below`` of its range.
    """

    step: float = Field(default=0.05, gt=0.0, le=0.25)
    determined_below: float = Field(default=0.1, gt=0.0, le=1.0)


def _seed_list(value: Any, name: str) -> tuple[int, ...]:
    if not isinstance(value, (list, tuple)) or not value:
        raise ValueError(f"{name} must be a non-empty list of seeds, e.g. [0, 1, 2]")
    if any(isinstance(v, bool) or not isinstance(v, int) or v < 0 for v in value):
        raise ValueError(f"{name} must hold non-negative integers, got {list(value)}")
    if len(set(value)) != len(value):
        raise ValueError(f"{name} must not repeat a seed, got {list(value)}")
    return tuple(value)


class IdentifySpec(_Model):
    """A validated identification spec (see the module docstring)."""

    title: str = ""
    notes: str = ""
    rig: str | None = None
    figures: str | None = None
    catalogue: str | None = None
    training: tuple[str, ...]
    held_out: tuple[str, ...] = ()
    seeds: tuple[int, ...] = (0,)
    held_out_seeds: tuple[int, ...] = (0, 1, 2)
    budget: Annotated[int, at_least_one("the budget must be at least 1 evaluation, got {value} "
                                        "(zero budget: nothing to identify)")]
    optimiser: Literal[OPTIMISERS] = "cma"
    seed: int = Field(default=0, ge=0)
    sigma0: float = Field(default=0.3, gt=0.0, le=1.0)
    popsize: int | None = Field(default=None, ge=2)
    parameters: dict[str, Bounds]
    identifiability: Identifiability = Identifiability()
    source: str = "<mapping>"

    @field_validator("training", "held_out", mode="before")
    @classmethod
    def _figure_ids(cls, value: Any, info) -> tuple:
        if not isinstance(value, (list, tuple)):
            raise ValueError("a list of figure ids, e.g. [\"P4\", \"Z2\"]")
        for figure in value:
            if not isinstance(figure, str) or not _FIGURE_ID.match(figure):
                raise ValueError(f"{figure!r} is not a figure id (a letter and a number, e.g. 'S1')")
        if len(set(value)) != len(value):
            raise ValueError(f"a figure is listed twice: {list(value)}")
        both = sorted(set(value) & set(info.data.get("training", ()))) \
            if info.field_name == "held_out" else []
        if both:
            raise ValueError(f"held-out figure {both[0]!r} is also a training figure: a "
                             "held-out figure must not be used to fit")
        return tuple(value)

    @field_validator("seeds", "held_out_seeds", mode="before")
    @classmethod
    def _seeds(cls, value: Any, info) -> tuple:
        return _seed_list(value, info.field_name)

    @field_validator("parameters")
    @classmethod
    def _parameter_keys(cls, value: dict) -> dict:
        if not value:
            raise ValueError("no parameters: name at least one declared uncertain value")
        for key in value:
            if not _KEY.match(key):
                raise ValueError(f"unknown parameter {key!r}: write rig.<section>.<key> or "
                                 "environment.<file>.<key>")
        return value

    @model_validator(mode="after")
    def _split(self):
        if not self.training:
            raise ValueError("training names no figure: the objective would be empty")
        if self.training == ("H1",):
            raise ValueError("H1 alone names no experiment: train on at least one figure "
                             "besides H1")
        return self

    @property
    def name(self) -> str:
        """The identification's id: the spec file's stem."""
        return Path(self.source).stem if self.source != "<mapping>" else "identify"

    def path(self, value: str | None) -> Path | None:
        """A path of the spec, relative to the spec file (None stays None)."""
        if value is None:
            return None
        candidate = Path(value)
        if not candidate.is_absolute() and self.source != "<mapping>":
            beside = Path(self.source).parent / candidate
            if beside.exists() or not candidate.exists():
                return beside
        return candidate


def parse_identify_spec(data: dict, *, file: str = "<mapping>") -> IdentifySpec:
    """Validate a parsed spec mapping; InputError naming the file and the key."""
    try:
        return IdentifySpec.model_validate({**data, "source": file})
    except ValidationError as exc:
        error = exc.errors()[0]
        key = ".".join(str(p) for p in error["loc"]) or "training"
        message = error["msg"].removeprefix("Value error, ")
        if error["type"] in ("missing", "extra_forbidden"):
            what = "missing key" if error["type"] == "missing" else "unknown key"
            message = f"{what}; e.g. {SPEC_EXAMPLE}"
        raise InputError(message, file=file, key=key) from None


def load_identify_spec(path: str | Path) -> IdentifySpec:
    """Read and validate an identification spec TOML file."""
    path = Path(path)
    data = read_toml(path, what="identification spec", error=InputError)
    return parse_identify_spec(data, file=str(path))
