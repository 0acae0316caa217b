"""The sections of an experiment that set up the rig: ``[setup]``, ``[ports.a]`` and
``[ports.b]``, ``[valve]``, ``[bench]`` and ``[environment]``.

Each is a frozen pydantic model whose values are SI floats (flows [m³/s], pressures [Pa],
temperatures [°C]) or signal specs (:mod:`hilqual.catalogue.signals`) in the unit of what they
command: port references in rad/s or Pa, the valve command in V.  The keys and their defaults
are listed in :mod:`hilqual.catalogue.schema`.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import ConfigDict, Discriminator, Field, Tag, field_validator, model_validator

from hilqual.catalogue._model import Model, si
from hilqual.catalogue.signals import VALVE_COMMAND_RANGE_V, signal_type, tag_of
from hilqual.units import parse_any_quantity

__all__ = [
    "PORT_MODES",
    "ENVIRONMENT_KINDS",
    "ABSOLUTE_ZERO_C",
    "SpeedSignal",
    "PressureSignal",
    "ValveSignal",
    "SwitchSignal",
    "Switch",
    "Setup",
    "SpeedPort",
    "PressurePort",
    "EnvironmentPort",
    "Port",
    "Ports",
    "Valve",
    "Bench",
    "Environment",
]

PORT_MODES = ("speed", "pressure", "environment")
ENVIRONMENT_KINDS = (
    "infinite_cylinder_flow_to_pressure",
    "infinite_cylinder_pressure_to_flow",
    "backhoe_boom",
)
#: 0 K in degC: no temperature is at or below it
ABSOLUTE_ZERO_C = -273.15

SpeedSignal = signal_type("rad/s")
PressureSignal = signal_type("Pa")
ValveSignal = signal_type("V", True, VALVE_COMMAND_RANGE_V)
SwitchSignal = signal_type("dimensionless", True, (0.0, 1.0))
#: ``true``/``false`` or a 0/1 signal (the pulse compensation switched on then off, Z4)
Switch = Annotated[
    Union[Annotated[bool, Tag("type=bool")], Annotated[SwitchSignal, Tag("type=signal")]],
    Discriminator(lambda v: "type=bool" if isinstance(v, bool) else "type=signal"),
]


class Setup(Model):
    """Rig-wide settings of one run."""

    pressure_controller: Literal["P1", "P2", "P3"] = "P3"
    pulse_compensation: Switch = False
    supply: Literal["regulated", "off"] = "regulated"
    supply_flow: float = Field(default=si("6 gpm", "m^3/s"), description="[m³/s]")
    oil_temperature: float = Field(default=30.0, description="initial oil temperature [°C]")

    @field_validator("supply_flow", mode="before")
    @classmethod
    def _flow(cls, value):
        flow = si(value, "m^3/s")
        if flow < 0:
            raise ValueError(f"supply_flow {value!r} must not be negative")
        return flow

    @field_validator("oil_temperature", mode="before")
    @classmethod
    def _temperature(cls, value):
        celsius = si(value, "degC")
        if celsius <= ABSOLUTE_ZERO_C:
            raise ValueError(f"oil_temperature {value!r} is at or below absolute zero "
                             f"({ABSOLUTE_ZERO_C:g} degC)")
        return celsius


class SpeedPort(Model):
    """A port whose motor follows a speed reference [rad/s]."""

    mode: Literal["speed"]
    reference: SpeedSignal


class PressurePort(Model):
    """A port whose motor follows a pressure reference [Pa]."""

    mode: Literal["pressure"]
    reference: PressureSignal


class EnvironmentPort(Model):
    """A port whose reference comes from the emulated environment (no ``reference`` key)."""

    mode: Literal["environment"]


Port = Annotated[
    Union[Annotated[SpeedPort, Tag("mode=speed")], Annotated[PressurePort, Tag("mode=pressure")],
          Annotated[EnvironmentPort, Tag("mode=environment")]],
    Discriminator(tag_of("mode"), custom_error_type="port_mode",
                  custom_error_message="a port needs mode = speed | pressure | environment"),
]


class Ports(Model):
    """Port A = rod side, port B = cap side (docs/CONTRACTS.md)."""

    a: Port
    b: Port


class Valve(Model):
    """The valve under test (PVG 32): its command signal [V], 6 neutral."""

    command: ValveSignal = Field(default_factory=lambda: _neutral_valve())


def _neutral_valve():
    from pydantic import TypeAdapter

    return TypeAdapter(ValveSignal).validate_python({"kind": "hold", "value": 6.0})


class Bench(Model):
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
        flow = si(value, "m^3/s")
        if not flow > 0:
            raise ValueError(f"bench flow {value!r} must be positive")
        return flow

    @field_validator("supply_pressure", mode="before")
    @classmethod
    def _pressure(cls, value):
        if value is None:
            return None
        pressure = si(value, "Pa")
        if not pressure > 0:
            raise ValueError(f"bench supply_pressure {value!r} must be positive")
        return pressure


class Environment(Model):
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
        return si(self.parameters[name], unit)
