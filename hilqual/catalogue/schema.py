"""The experiment schema of the catalogue (DESIGN.md §5), pydantic with unknown keys rejected.

One TOML file = one experiment.  Every value with a unit is a string (``"300 psi"``,
``"2.1 gpm"``, ``"0.1 normalized"``) parsed once into SI floats; the original wording of each
signal is kept (``spec.wording``).  Keys (see ``experiments/README.md`` for a full example):

Top level
    ``id``        str, begins with a figure id it reproduces: ``"S1-speed-chirp"`` (DESIGN §9)
    ``title``     str
    ``figures``   list of figure ids of ``reference_data/thesis/figures.toml``; contains the
                  id's prefix.  Optional: a lab's own experiment (``figures`` absent or
                  ``[]``) claims no thesis figure and carries its own ``[[criteria]]``
    ``rig``       rig name in ``reference_data/rigs/`` (``"gatech-2005"``) or a path to a rig
                  file (relative to the experiment file); default ``"gatech-2005"``
    ``duration``  time > 0 and at most :data:`MAX_DURATION_S` (20 min), e.g. ``"12 s"``
    ``seed``      int 0 … 2³²−1 (noise generators), default 0
    ``notes``     free text
    ``expected_unfit``  the thesis's words and page where the 2005 rig itself failed this
                  experiment (C1, C2, B5, Z3 only, REQUIREMENTS.md): its H1 and requirements are
                  expected to fail (an expected failure does not fail the gate, a pass does)
``[setup]``
    ``pressure_controller``  ``"P1"`` (PID only, Fig. 14) | ``"P2"`` (lookup + D, Fig. 15) |
                             ``"P3"`` (final, Fig. 23; default)
    ``pulse_compensation``   bool or a 0/1 signal (on then off, Z4); default false
    ``supply``               ``"regulated"`` (Moog valve held at ``supply_flow``; default) |
                             ``"off"``
    ``supply_flow``          flow, default ``"6 gpm"``
    ``oil_temperature``      initial oil temperature, default ``"30 degC"``
``[ports.a]``, ``[ports.b]`` (a = rod side, b = cap side; both required)
    ``mode``       ``"speed"`` | ``"pressure"`` | ``"environment"``
    ``reference``  a signal (see :mod:`hilqual.catalogue.signals`) in speed or pressure units;
                   required for speed/pressure, forbidden for environment
``[valve]``
    ``command``    a signal of the PVG 32 command in volts, bare numbers allowed, 3…9 V;
                   default ``{kind = "hold", value = 6.0}`` (neutral)
``[environment]`` (required when a port is in environment mode, forbidden otherwise)
    ``kind``       ``"infinite_cylinder_flow_to_pressure"`` |
                   ``"infinite_cylinder_pressure_to_flow"`` | ``"backhoe_boom"``
    other keys     passed to the environment as written (unit strings, numbers, booleans);
                   each must parse as a quantity; the environment validates them
``[[metrics]]``
    ``name``       DESIGN §9 metric name with unit suffix, unique in the experiment
    ``kind``       one of :data:`hilqual.qualify.kinds.METRIC_KINDS`
    ``input``      trace column of the reference/input (optional)
    ``output``     trace column measured
    ``window``     ``["1 s", "11 s"]``, inside [0, duration] (optional)
    ``options``    table of keyword arguments for the metric (optional, passed through)
``[[criteria]]``, a thesis figure's check
    ``figure``     a figure id of this experiment's ``figures``
    ``metric``     one of this experiment's ``metrics`` names, with a check in figures.toml
    ``band``       optional narrower band (same forms as figures.toml); never wider
``[[criteria]]``, the user's own (no ``figure``): kind ``user``, provenance ``user``, required
by the gate (a lab writes it as its acceptance test; see README)
    ``name``       the criterion's name, unique in the experiment: ``"leak-at-1500-psi"``
    ``metric``     one of this experiment's ``metrics`` names
    ``band``       required: ``{ at_most = 5.0 }`` and the other figures.toml forms
    ``reason``     optional: why the band is what it is (shown in the report)
``[sweep]``
    ``"dotted.key" = [value, ...]``: run the experiment once per combination; the key must
    exist in the file (``environment.inertia``) or address the rig (``rig.…``)
``[trace_baseline]`` (optional; :mod:`hilqual.catalogue.baseline`)
    ``signals``, ``time_tolerance``, ``relative_tolerance``, ``value_tolerance``: which
    trace columns are compared with the approved run's traces, and the tube's tolerances

The module is longer than 450 lines because the experiment schema is one model: its
sections, their validators and the cross-key checks read together.
"""

from __future__ import annotations

import difflib
import math
import re
from typing import Annotated, Any, Iterator, Literal, Mapping, Union

from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    Tag,
    field_validator,
    model_validator,
)

from hilqual.catalogue.baseline import EXAMPLE as _BASELINE_EXAMPLE
from hilqual.catalogue.baseline import TraceBaseline
from hilqual.catalogue.index import EXAMPLES
from hilqual.catalogue.signals import VALVE_COMMAND_RANGE_V, signal_type, tag_of
from hilqual.limits import MAX_SEED
from hilqual.qualify.figures import metric_unit, parse_band
from hilqual.qualify.kinds import METRIC_KINDS, parse_options
from hilqual.units import parse_any_quantity, quantity_problem

__all__ = [
    "Bench",
    "PORT_MODES",
    "ENVIRONMENT_KINDS",
    "SECTION_EXAMPLES",
    "MAX_DURATION_S",
    "finite_band",
    "Setup",
    "SpeedPort",
    "PressurePort",
    "EnvironmentPort",
    "Ports",
    "Valve",
    "Environment",
    "MetricSpec",
    "CriterionSpec",
    "Experiment",
    "TraceBaseline",
    "consistency_problems",
]

PORT_MODES = ("speed", "pressure", "environment")
ENVIRONMENT_KINDS = (
    "infinite_cylinder_flow_to_pressure",
    "infinite_cylinder_pressure_to_flow",
    "backhoe_boom",
)
_ID_RE = re.compile(r"([A-Z][0-9]{1,2})-[a-z0-9]+(?:-[a-z0-9]+)*")   # always fullmatch
_COLUMN_RE = re.compile(r"[a-z][a-z0-9_]*")
_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
#: The longest experiment [s]: twice the thesis's 10-minute run (p. 60, R15).  A trace is
#: 1 kHz × ~35 float columns, so 1200 s is ≈ 340 MB in memory per run (and per worker).
MAX_DURATION_S = 1200.0
#: 0 K in degC: no temperature is at or below it
ABSOLUTE_ZERO_C = -273.15

#: One valid entry per top-level key, shown in parse errors.
SECTION_EXAMPLES = {
    **EXAMPLES,
    "rig": 'rig = "gatech-2005"',
    "duration": 'duration = "12 s"',
    "seed": "seed = 0",
    "expected_unfit": 'expected_unfit = "the pressure control scheme was largely ineffective (p. 71)"',
    "notes": 'notes = "free text"',
    "setup": '[setup] pressure_controller = "P3", pulse_compensation = false, '
             'supply = "regulated", supply_flow = "6 gpm", oil_temperature = "30 degC"',
    "ports": '[ports.a] mode = "speed", reference = {kind = "hold", value = "0.1 normalized"}'
             ' / [ports.b] mode = "pressure", reference = {kind = "hold", value = "100 psi"}',
    "valve": '[valve] command = {kind = "sequence", points = [["0 s", 6.0], ["2 s", 5.25]]}',
    "bench": '[bench] port = "a", flow = "3.5 gpm", supply_pressure = "1000 psi"',
    "environment": '[environment] kind = "infinite_cylinder_pressure_to_flow", '
                   'mass = "30000 lb", viscous_friction = "600 lbf/normalized"',
    "metrics": '[[metrics]] name = "bandwidth_90deg_hz", kind = "chirp", '
               'input = "ref_speed_a_rad_s", output = "speed_meas_a_rad_s", '
               'window = ["1 s", "11 s"]',
    "criteria": '[[criteria]] figure = "S1", metric = "bandwidth_90deg_hz"  or, your own: '
                '[[criteria]] name = "leak-at-1500-psi", metric = "leak_speed_normalized", '
                'band = { at_most = 0.005 }',
    "sweep": '[sweep] "environment.inertia" = ["1000 kg*m^2", "250 kg*m^2"]',
    "trace_baseline": _BASELINE_EXAMPLE,
}


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)


def _si(value: Any, unit: str) -> float:
    result, problem = quantity_problem(value, unit)
    if problem is not None:
        raise ValueError(problem)
    return result


def _positive_time(value: Any) -> float:
    seconds = _si(value, "[time]")
    if seconds <= 0:
        raise ValueError(f"duration {value!r} must be positive")
    if seconds > MAX_DURATION_S:
        raise ValueError(f"duration {value!r} is longer than {MAX_DURATION_S:g} s (20 min, "
                         "twice the thesis's 10-minute run, p. 60): a 1 kHz trace that long "
                         "does not fit in memory")
    return seconds


SpeedSignal = signal_type("rad/s")
PressureSignal = signal_type("Pa")
ValveSignal = signal_type("V", True, VALVE_COMMAND_RANGE_V)
SwitchSignal = signal_type("dimensionless", True, (0.0, 1.0))
#: ``true``/``false`` or a 0/1 signal (the pulse compensation switched on then off, Z4)
Switch = Annotated[
    Union[Annotated[bool, Tag("type=bool")], Annotated[SwitchSignal, Tag("type=signal")]],
    Discriminator(lambda v: "type=bool" if isinstance(v, bool) else "type=signal"),
]


class Setup(_Model):
    """Rig-wide settings of one run."""

    pressure_controller: Literal["P1", "P2", "P3"] = "P3"
    pulse_compensation: Switch = False
    supply: Literal["regulated", "off"] = "regulated"
    supply_flow: float = Field(default=_si("6 gpm", "m^3/s"), description="[m³/s]")
    oil_temperature: float = Field(default=30.0, description="initial oil temperature [°C]")

    @field_validator("supply_flow", mode="before")
    @classmethod
    def _flow(cls, value):
        flow = _si(value, "m^3/s")
        if flow < 0:
            raise ValueError(f"supply_flow {value!r} must not be negative")
        return flow

    @field_validator("oil_temperature", mode="before")
    @classmethod
    def _temperature(cls, value):
        celsius = _si(value, "degC")
        if celsius <= ABSOLUTE_ZERO_C:
            raise ValueError(f"oil_temperature {value!r} is at or below absolute zero "
                             f"({ABSOLUTE_ZERO_C:g} degC)")
        return celsius


class SpeedPort(_Model):
    """A port whose motor follows a speed reference [rad/s]."""

    mode: Literal["speed"]
    reference: SpeedSignal


class PressurePort(_Model):
    """A port whose motor follows a pressure reference [Pa]."""

    mode: Literal["pressure"]
    reference: PressureSignal


class EnvironmentPort(_Model):
    """A port whose reference comes from the emulated environment (no ``reference`` key)."""

    mode: Literal["environment"]


Port = Annotated[
    Union[Annotated[SpeedPort, Tag("mode=speed")], Annotated[PressurePort, Tag("mode=pressure")],
          Annotated[EnvironmentPort, Tag("mode=environment")]],
    Discriminator(tag_of("mode"), custom_error_type="port_mode",
                  custom_error_message="a port needs mode = speed | pressure | environment"),
]


class Ports(_Model):
    """Port A = rod side, port B = cap side (docs/CONTRACTS.md)."""

    a: Port
    b: Port


class Valve(_Model):
    """The valve under test (PVG 32): its command signal [V], 6 neutral."""

    command: ValveSignal = Field(default_factory=lambda: _neutral_valve())


def _neutral_valve():
    from pydantic import TypeAdapter

    return TypeAdapter(ValveSignal).validate_python({"kind": "hold", "value": 6.0})


class Bench(_Model):
    """A bench source on one port in place of the valve under test (thesis Fig. 12, p. 28).

    The development circuit of the first two pressure controllers: "Flow was controlled with a
    Moog valve set to a constant value so that approximately 3-4 GPM was sent through the
    hydraulic motor at a supply pressure of 1000 psi" (p. 28), the transducer at the motor.
    With ``supply_pressure`` the source is that valve from that supply: at a fixed opening sized
    to pass ``flow`` at the port's initial pressure (``Q = k sqrt(p_s - p)``: less flow at a
    higher port pressure, the orifice's damping), or with ``regulated`` its opening set each
    controller step to pass ``flow`` at the measured pressure drop (the flow controller's
    feed-forward on the Moog's pressure drop, p. 59, Fig. 39); without it an ideal flow source.
    """

    port: Literal["a", "b"]
    flow: float = Field(description="[m³/s] at the port's initial pressure")
    supply_pressure: float | None = Field(default=None, description="[Pa] gauge")
    regulated: bool = Field(default=False, description="the opening follows the measured pressure drop")

    @field_validator("flow", mode="before")
    @classmethod
    def _flow(cls, value):
        flow = _si(value, "m^3/s")
        if not flow > 0:
            raise ValueError(f"bench flow {value!r} must be positive")
        return flow

    @field_validator("supply_pressure", mode="before")
    @classmethod
    def _pressure(cls, value):
        if value is None:
            return None
        pressure = _si(value, "Pa")
        if not pressure > 0:
            raise ValueError(f"bench supply_pressure {value!r} must be positive")
        return pressure


class Environment(_Model):
    """The emulated load; keys other than ``kind`` are passed through as written."""

    model_config = ConfigDict(extra="allow", frozen=True)

    kind: Literal[ENVIRONMENT_KINDS]

    @model_validator(mode="after")
    def _parameters_parse(self):
        for name, value in self.parameters.items():
            if isinstance(value, bool):
                continue
            try:
                parse_any_quantity(value)
            except ValueError as exc:
                raise ValueError(f"environment.{name}: {exc}") from None
        return self

    @property
    def parameters(self) -> dict[str, Any]:
        """The environment's own keys, as written (unit strings, numbers, booleans)."""
        return dict(self.__pydantic_extra__ or {})

    def quantity(self, name: str, unit: str) -> float:
        """One parameter in ``unit`` (or SI base units for a ``"[dimension]"``)."""
        return _si(self.parameters[name], unit)


def _window(value: Any) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ValueError('window = ["start", "stop"], e.g. ["1 s", "11 s"]')
    start, stop = (_si(v, "[time]") for v in value)
    if start < 0 or stop <= start:
        raise ValueError(f"window {list(value)} must satisfy 0 ≤ start < stop")
    return (start, stop)


class MetricSpec(_Model):
    """Which metric to compute on which trace columns and time window.

    ``options`` are kept as written (for the report); ``typed_options`` is their validated
    model (:mod:`hilqual.qualify.options`): an unknown or malformed option fails here.
    """

    name: str
    kind: str
    input: str | None = None
    output: str | None = None
    window: tuple[float, float] | None = None
    options: Mapping[str, Any] = Field(default_factory=dict)

    _typed: Any = PrivateAttr(default=None)

    @field_validator("kind", mode="before")
    @classmethod
    def _known_kind(cls, value):
        if value not in METRIC_KINDS:  # the registry's message: "did you mean", the kinds
            parse_options(str(value), {})
        return value

    @model_validator(mode="after")
    def _typed_options(self):
        self._typed = parse_options(self.kind, self.options)
        return self

    @property
    def typed_options(self):
        """The options as their typed model (SI values, defaults filled in)."""
        return self._typed

    def columns(self) -> tuple[str, ...]:
        """Every trace column the metric reads (input, output, columns, minus, pairs)."""
        opts = self._typed
        names = [self.input, self.output, *(getattr(opts, "columns", None) or ()),
                 getattr(opts, "minus", None),
                 *(c for pair in getattr(opts, "pairs", ()) for c in pair)]
        return tuple(dict.fromkeys(n for n in names if n))

    @field_validator("name")
    @classmethod
    def _name(cls, value: str) -> str:
        metric_unit(value)
        return value

    @field_validator("input", "output")
    @classmethod
    def _column(cls, value: str | None) -> str | None:
        if value is not None and not _COLUMN_RE.fullmatch(value):
            raise ValueError(f"trace column {value!r} must be snake_case (docs/CONTRACTS.md)")
        return value

    _window = field_validator("window", mode="before")(classmethod(lambda cls, v: _window(v)))

    @property
    def unit(self) -> str:
        return metric_unit(self.name)


def finite_band(value: Any):
    """A band table (figures.toml forms) whose numbers are all finite, parsed."""
    if isinstance(value, dict):
        numbers = [v for x in value.values() for v in (x if isinstance(x, list) else [x])]
        bad = [v for v in numbers if isinstance(v, float) and not math.isfinite(v)]
        if bad:
            raise ValueError(f"band {value!r} holds {bad[0]}: every number of a band must be "
                             "finite")
    return parse_band(value)


class CriterionSpec(_Model):
    """A figure check to apply to one of the experiment's metrics, or the user's own
    criterion (``name`` and ``band``, no ``figure``)."""

    figure: str | None = None
    name: str | None = None
    metric: str
    band: Any = None
    reason: str | None = Field(default=None, min_length=1)

    @field_validator("band", mode="before")
    @classmethod
    def _band(cls, value: Any):
        return None if value is None else finite_band(value)

    @field_validator("name")
    @classmethod
    def _name(cls, value: str | None) -> str | None:
        if value is not None and not _NAME_RE.fullmatch(value):
            raise ValueError(f"name {value!r}: letters, digits, '-', '_' and '.', e.g. "
                             "'leak-at-1500-psi'")
        return value

    @model_validator(mode="after")
    def _figure_or_own(self):
        if self.figure is not None and (self.name is not None or self.reason is not None):
            raise ValueError("a criterion names a thesis figure (figure = ...) or is your own "
                             "(name = ..., band = ..., reason = ...), not both")
        if self.figure is None and (self.name is None or self.band is None):
            raise ValueError("a criterion needs figure = \"S1\" (a thesis figure's check), or "
                             "name = ... and band = ... (your own)")
        return self

    @property
    def is_user(self) -> bool:
        """The user's own criterion (no thesis figure)."""
        return self.figure is None


class Experiment(_Model):
    """One catalogue entry, validated; SI floats inside (see the module docstring)."""

    id: str
    title: str = Field(min_length=1)
    figures: tuple[str, ...] = ()
    rig: str = "gatech-2005"
    duration: float
    seed: int = Field(default=0, ge=0, le=MAX_SEED)
    notes: str = ""
    expected_unfit: str | None = Field(default=None, min_length=1)
    setup: Setup = Field(default_factory=Setup)
    ports: Ports
    valve: Valve = Field(default_factory=Valve)
    environment: Environment | None = None
    bench: Bench | None = None
    metrics: tuple[MetricSpec, ...] = Field(min_length=1)
    criteria: tuple[CriterionSpec, ...] = ()
    sweep: Mapping[str, tuple[Any, ...]] = Field(default_factory=dict)
    trace_baseline: TraceBaseline = Field(default_factory=TraceBaseline)

    _source: Any = PrivateAttr(default=None)
    _rig_path: Any = PrivateAttr(default=None)

    @field_validator("seed", mode="before")
    @classmethod
    def _seed(cls, value):
        if isinstance(value, bool):
            raise ValueError(f"seed must be a whole number (0 to {MAX_SEED}), got {value!r}")
        return value

    @field_validator("id")
    @classmethod
    def _id(cls, value: str) -> str:
        if not _ID_RE.fullmatch(value):
            raise ValueError(f"id {value!r} must begin with a figure id and a dash, then "
                             "lower-case words joined by dashes, e.g. 'S1-speed-chirp'")
        return value

    _duration = field_validator("duration", mode="before")(
        classmethod(lambda cls, v: _positive_time(v))
    )

    @field_validator("sweep", mode="before")
    @classmethod
    def _sweep_lists(cls, value: Any):
        if not isinstance(value, dict):
            raise ValueError("sweep is a table: dotted key -> list of values")
        for key, values in value.items():
            if not isinstance(values, list) or not values:
                raise ValueError(f"sweep {key!r} needs a non-empty list of values")
        return {key: tuple(values) for key, values in value.items()}

    @property
    def source(self):
        """The file the experiment was loaded from (set by the loader)."""
        return self._source

    @property
    def rig_path(self):
        """The resolved rig file (set by the loader)."""
        return self._rig_path

    def metric(self, name: str) -> MetricSpec:
        """This experiment's metric spec called ``name``."""
        for spec in self.metrics:
            if spec.name == name:
                return spec
        raise KeyError(name)

    def change_times(self) -> tuple[float, ...]:
        """Every time a command of the experiment changes [s], sorted (port references,
        valve command, switches; an environment's references are not commands)."""
        return tuple(sorted({t for spec in self.signals().values() for t in spec.change_times()}))

    def signals(self) -> dict[str, Any]:
        """Every signal spec of the experiment by dotted key."""
        found = {f"ports.{p}.reference": getattr(self.ports, p).reference
                 for p in ("a", "b") if hasattr(getattr(self.ports, p), "reference")}
        found["valve.command"] = self.valve.command
        if not isinstance(self.setup.pulse_compensation, bool):
            found["setup.pulse_compensation"] = self.setup.pulse_compensation
        return found


def consistency_problems(experiment: Experiment) -> Iterator[tuple[str, str]]:
    """Cross-key problems of one experiment, as (dotted key, problem) pairs."""
    prefix = _ID_RE.fullmatch(experiment.id).group(1)
    if experiment.figures and prefix not in experiment.figures:
        yield "id", (f"id begins with {prefix!r}, which is not in figures "
                     f"{list(experiment.figures)}")
    env_ports = [p for p in ("a", "b") if getattr(experiment.ports, p).mode == "environment"]
    if env_ports and experiment.environment is None:
        yield f"ports.{env_ports[0]}.mode", "mode 'environment' needs an [environment] table"
    if experiment.environment is not None and not env_ports:
        yield "environment", "an [environment] needs a port with mode = 'environment'"
    if experiment.bench is not None:
        yield from _bench_problems(experiment)
    for key, spec in experiment.signals().items():
        late = [t for t in spec.times() if t > experiment.duration]
        if late:
            yield key, (f"time {late[0]:g} s is after the end of the experiment "
                        f"(duration {experiment.duration:g} s)")
    yield from _metric_problems(experiment)
    yield from _baseline_problems(experiment)


def _baseline_problems(experiment: Experiment) -> Iterator[tuple[str, str]]:
    """The columns ``[trace_baseline]`` names must be trace columns."""
    known = trace_columns(experiment)
    given = experiment.trace_baseline
    for n, column in enumerate(given.signals or ()):
        if column not in known:
            yield f"trace_baseline.signals[{n}]", _column_problem(column, known)
    for column in given.value_tolerance:
        if column not in known:
            yield f"trace_baseline.value_tolerance.{column}", _column_problem(column, known)


def _bench_problems(experiment: Experiment) -> Iterator[tuple[str, str]]:
    """A bench replaces the valve on its port and the regulated supply (Fig. 12)."""
    bench = experiment.bench
    if getattr(experiment.ports, bench.port).mode == "environment":
        yield "bench.port", (f"port {bench.port!r} is an environment port; a bench feeds a "
                             "speed- or pressure-controlled motor")
    if experiment.setup.supply != "off":
        yield "setup.supply", ("a [bench] experiment runs on the bench circuit of Fig. 12 "
                               "(its own supply); set supply = \"off\"")
    if bench.regulated and bench.supply_pressure is None:
        yield "bench.regulated", ("a regulated bench valve needs the supply it throttles: "
                                  "give bench.supply_pressure")


def trace_columns(experiment: Experiment) -> tuple[str, ...]:
    """The trace columns an experiment's metrics may read: the rigs' (docs/CONTRACTS.md: the
    motor rig's and the servo-valve rig's; a rig without one gives "not provided") and its
    environment's signals (``env_`` prefix)."""
    from hilqual.rig.engine import TRACE_COLUMNS
    from hilqual.servovalve.engine import TRACE_COLUMNS as SERVO_COLUMNS

    columns = list(TRACE_COLUMNS) + [c for c in SERVO_COLUMNS if c not in TRACE_COLUMNS]
    if experiment.environment is not None:
        from hilqual.environments.dispatch import ENVIRONMENTS

        columns += [f"env_{name}" for name in ENVIRONMENTS[experiment.environment.kind].signal_names]
    return tuple(columns)


def _column_problem(column: str, known: tuple[str, ...]) -> str:
    guess = difflib.get_close_matches(column, known, n=1)
    hint = f"did you mean {guess[0]!r}? " if guess else ""
    return f"no trace column {column!r}; {hint}columns: docs/CONTRACTS.md"


def _reference_problems(n: int, spec: MetricSpec, earlier: list[str]) -> Iterator[tuple[str, str]]:
    """Metrics named by ``at_metric`` and ``of`` must be measured before this one."""
    opts = spec.typed_options
    named = [("at_metric", getattr(opts, "at_metric", None))]
    named += [("of", name) for name in (opts.of or ())]
    for key, name in named:
        if name is not None and name not in earlier:
            guess = difflib.get_close_matches(name, earlier, n=1)
            hint = f"; did you mean {guess[0]!r}?" if guess else ""
            yield (f"metrics[{n}].options.{key}",
                   f"{name!r} is not a metric defined before {spec.name!r}{hint}")


def _metric_problems(experiment: Experiment) -> Iterator[tuple[str, str]]:
    from hilqual.rig.params import RIG_SCHEMA

    names = [m.name for m in experiment.metrics]
    known = trace_columns(experiment)
    rig_keys = [f"{section}.{key}" for section, keys in RIG_SCHEMA.items() for key in keys]
    for n, spec in enumerate(experiment.metrics):
        if names.count(spec.name) > 1:
            yield f"metrics[{n}].name", f"metric {spec.name!r} defined twice"
        if spec.window is not None and spec.window[1] > experiment.duration:
            yield f"metrics[{n}].window", (f"window ends at {spec.window[1]:g} s, after the "
                                           f"duration {experiment.duration:g} s")
        for column in spec.columns():
            if column not in known:
                where = "input" if column == spec.input else "output" if column == spec.output else "options"
                yield f"metrics[{n}].{where}", _column_problem(column, known)
        yield from _reference_problems(n, spec, names[:n])
        if spec.kind == "rig_parameter":
            opts = spec.typed_options
            for key in (*opts.keys, opts.minus_parameter):
                if key is not None and key not in rig_keys:
                    guess = difflib.get_close_matches(key, rig_keys, n=1)
                    hint = f"; did you mean {guess[0]!r}?" if guess else ""
                    yield f"metrics[{n}].options", f"no rig parameter {key!r}{hint}"
    own = [c.name for c in experiment.criteria if c.is_user]
    for n, criterion in enumerate(experiment.criteria):
        if criterion.metric not in names:
            yield f"criteria[{n}].metric", (f"metric {criterion.metric!r} is not defined in "
                                            f"[[metrics]] (defined: {names})")
        if criterion.is_user:
            if own.count(criterion.name) > 1:
                yield f"criteria[{n}].name", f"criterion name {criterion.name!r} used twice"
            continue
        if criterion.figure not in experiment.figures:
            yield f"criteria[{n}].figure", (f"figure {criterion.figure!r} is not in this "
                                            f"experiment's figures {list(experiment.figures)}")
