"""The rig boundary: what the runner asks of any rig, and the plain values that cross it.

A *rig adapter* turns an experiment's stimulus -- the rig's :class:`hilqual.rig.Scenario`
(port modes and references per 1 ms step, valve command, supply, pressure-controller
design, environment) -- into a 1 kHz trace in SI with the columns of docs/CONTRACTS.md
that the rig can provide (``time_s`` first; columns it cannot provide are absent).  The
bundled twin is one adapter (:mod:`.twin`), an FMU another (:mod:`.fmu`), a folder of a
real rig's recordings a third (:mod:`.recorded`).

This module holds the protocol, the column-unit rule (:func:`hilqual.columns.column_unit`)
and the per-step command profile of a scenario that the FMU adapter and ``hilqual stimuli
export`` share.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, Protocol, runtime_checkable

import numpy as np
import pandas as pd

from hilqual.columns import column_unit
from hilqual.errors import InputError
from hilqual.series import per_step

__all__ = ["RigAdapter", "AdapterKind", "CommandProfile", "command_profile", "column_unit",
           "file_sha256", "MODE_CODES", "PORT_REFERENCE_COLUMNS", "reference_columns"]

AdapterKind = Literal["twin", "fmu", "recorded", "servo_valve"]

#: Port mode -> integer code of the FMU inputs ``mode_a``/``mode_b`` (docs/FMU.md).
MODE_CODES = {"off": 0, "torque": 1, "speed": 2, "pressure": 3}

#: Reference column of a port in each mode (NaN in the other columns, as the twin writes).
PORT_REFERENCE_COLUMNS = {"speed": "ref_speed_{port}_rad_s", "pressure": "ref_pressure_{port}_pa"}


@runtime_checkable
class RigAdapter(Protocol):
    """What the runner asks of a rig: describe yourself, say your sensor ranges, run.

    Attributes
    ----------
    kind : "twin" | "fmu" | "recorded" | "servo_valve"
    runs_quiet : bool
        The rig can run an experiment again quiet (:meth:`quiet`).
    parameters : hilqual.rig.RigParameters
        The rig-file values the harness side needs to build a scenario (controller step,
        motor displacement and nominal speed for the environments) and to measure (torque
        limit, ``rig_parameter`` metrics).  For the twin, the simulated rig itself; for an
        FMU or recorded runs, the rig file the FMU-rig file names (default the thesis rig).
    """

    kind: AdapterKind
    runs_quiet: bool

    @property
    def parameters(self): ...

    def describe(self) -> dict:
        """``name``, ``description``, ``kind``, ``file`` and its ``sha256`` (recorded runs:
        ``traces`` = {experiment id: {"file", "sha256"}} of the traces read so far)."""

    def sensor_full_scale(self) -> dict[str, float]:
        """Full-scale reading [Pa] of each pressure-sensor column; empty when unknown."""

    def quiet(self) -> "RigAdapter | None":
        """The same rig with its sensor noise, quantisation and gear ripple off and the same
        controller tables, or None when the rig cannot run quiet (an FMU, recorded runs):
        requirement H1's limit-cycle check then reads the record."""

    def run(self, experiment_id: str, scenario, seed: int) -> pd.DataFrame:
        """The 1 kHz trace (SI, ``time_s`` first) of ``scenario``.

        Raises an :class:`~hilqual.errors.InputError` subclass for bad input (naming the
        file) and :class:`~hilqual.errors.SimulationError` for a run that diverged.
        """


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def reference_columns(port: str, mode: str, reference: np.ndarray) -> dict[str, np.ndarray]:
    """The ``ref_pressure_x_pa`` and ``ref_speed_x_rad_s`` columns of one port.

    The column of the port's mode holds ``reference`` [Pa or rad/s]; the other is NaN, as
    the twin writes them (docs/CONTRACTS.md).  A torque or off port has both NaN.
    """
    nan = np.full(reference.shape, math.nan)
    return {template.format(port=port): (reference if mode == kind else nan)
            for kind, template in PORT_REFERENCE_COLUMNS.items()}


@dataclass(frozen=True)
class CommandProfile:
    """A scenario's commands, one value per controller step (what a real target replays).

    Attributes
    ----------
    time_s : ndarray  [s] ``k * dt``
    modes : dict  port ("a", "b") -> mode name (``off``/``torque``/``speed``/``pressure``);
        an environment port has the mode its environment declares
    environment_ports : tuple of str  ports whose reference the environment computes
    references : dict  port -> ndarray [N*m, rad/s or Pa by mode]; NaN on environment ports
        (computed online) and on ``off`` ports
    valve_cmd_v : ndarray  [V] (6 neutral)
    pulse_compensation : ndarray  0/1 (thesis Fig. 31)
    supply_flow_m3_s : ndarray  [m^3/s] flow reference of the supply; 0 when it is off
    """

    time_s: np.ndarray
    modes: dict
    environment_ports: tuple
    references: dict
    valve_cmd_v: np.ndarray
    pulse_compensation: np.ndarray
    supply_flow_m3_s: np.ndarray

    @property
    def samples(self) -> int:
        return self.time_s.size

    def mode_code(self, port: str) -> int:
        """The FMU integer code of a port's mode (:data:`MODE_CODES`)."""
        return MODE_CODES[self.modes[port]]

    def table(self) -> pd.DataFrame:
        """The profile as a stimulus table: ``time_s``, ``valve_cmd_v``, ``mode_a``,
        ``ref_a`` ..., ``pulse_compensation``, ``supply_flow_m3_s`` and the reference
        columns of docs/CONTRACTS.md (SI)."""
        columns = {"time_s": self.time_s, "valve_cmd_v": self.valve_cmd_v}
        for port in ("a", "b"):
            columns[f"mode_{port}"] = np.full(self.samples, float(self.mode_code(port)))
            columns[f"ref_{port}"] = self.references[port]
        for port in ("a", "b"):
            columns.update(reference_columns(port, self.modes[port], self.references[port]))
        columns["pulse_compensation"] = self.pulse_compensation
        columns["supply_flow_m3_s"] = self.supply_flow_m3_s
        return pd.DataFrame(columns)


def command_profile(scenario, dt: float, default_supply_flow: float) -> CommandProfile:
    """The per-step commands of a :class:`hilqual.rig.Scenario`.

    Parameters
    ----------
    scenario : hilqual.rig.Scenario
    dt : float
        Controller step [s] (1 ms, thesis p. 57).
    default_supply_flow : float
        Supply flow reference [m^3/s] when the scenario gives none (the rig's
        ``supply.flow_reference``).

    Raises
    ------
    InputError
        Bad duration, unknown mode, a mode without reference, an environment port without
        an environment, or a series of the wrong length.
    """
    duration = scenario.duration_s
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise InputError(f"duration must be a positive number of seconds, got {duration!r}",
                         key="duration")
    n = int(round(duration / dt))
    env = scenario.environment
    modes, references, env_ports = {}, {}, []
    for index, port in enumerate(("a", "b")):
        setup = getattr(scenario, f"port_{port}")
        if setup.mode == "environment":
            if env is None:
                raise InputError("mode 'environment' needs an environment", key=f"ports.{port}.mode")
            modes[port] = env.port_modes[index]
            references[port] = np.full(n, math.nan)
            env_ports.append(port)
            continue
        if setup.mode not in MODE_CODES:
            raise InputError(f"unknown port mode {setup.mode!r} (allowed: "
                             f"{', '.join(MODE_CODES)}, environment)", key=f"ports.{port}.mode")
        if setup.mode != "off" and setup.reference is None:
            raise InputError(f"mode {setup.mode!r} needs a reference", key=f"ports.{port}.reference")
        modes[port] = setup.mode
        references[port] = per_step(setup.reference, n, f"ports.{port}.reference", math.nan)
    supply = per_step(scenario.supply_flow, n, "setup.supply_flow", default_supply_flow)
    if scenario.supply == "off":
        supply[:] = 0.0
    return CommandProfile(
        time_s=np.arange(n) * dt, modes=modes, environment_ports=tuple(env_ports),
        references=references,
        valve_cmd_v=per_step(scenario.valve_command, n, "valve.command", 6.0),
        pulse_compensation=per_step(scenario.pulse_compensation, n, "setup.pulse_compensation", 0.0),
        supply_flow_m3_s=supply)
