"""An FMU (FMI 2.0 or 3.0 co-simulation, through FMPy) as a rig adapter.

Each run instantiates the FMU once and steps it at the 1 ms controller step with FMPy's
low-level API (values set and read by value reference, no ``simulate_fmu`` per step).
At every step k (t = k dt), in this order (docs/FMU.md):

1. read the FMU's outputs at t (trace row k);
2. when the scenario has an environment, step it on the harness side with the measured
   ``[pressure_a_pa, pressure_b_pa, speed_meas_a_rad_s, speed_meas_b_rad_s, valve_cmd_v]``
   (the signals the controller sees, docs/CONTRACTS.md "Environment step"); its ``out[0]``
   and ``out[1]`` are the references of the environment ports;
3. set the inputs of step k (valve command, references; SI converted to the FMU's units);
4. ``doStep(t, dt)``.

The trace holds ``time_s``, the FMU's outputs converted to SI, and what the harness set:
``valve_cmd_v``, ``ref_pressure_x_pa`` / ``ref_speed_x_rad_s`` (NaN when the port is not in
that mode, as the twin writes them) and the environment's ``env_*`` signals.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import weakref
from pathlib import Path

import numpy as np
import pandas as pd

from hilqual.adapters.base import command_profile, file_sha256, reference_columns
from hilqual.adapters.fmu_rig import FmuError, FmuRig, fmu_rig_from_fmu, load_fmu_rig
from hilqual.environments.dispatch import MAX_SIGNALS, environment_step
from hilqual.errors import SimulationError
from hilqual.rig import TRACE_COLUMNS

__all__ = ["FmuAdapter", "ENVIRONMENT_MEASURED"]

#: Outputs an environment reads each step, in the order of its ``measured`` array.
ENVIRONMENT_MEASURED = ("pressure_a_pa", "pressure_b_pa", "speed_meas_a_rad_s", "speed_meas_b_rad_s")

# FMI type name -> FMPy setter/getter suffix (FMI 2.0: Real/Integer/Boolean/Enumeration;
# FMI 3.0: Float64, Int32 ...).
_ACCESS = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean",
           "Float64": "Float64", "Float32": "Float32", "Int8": "Int8", "UInt8": "UInt8",
           "Int16": "Int16", "UInt16": "UInt16", "Int32": "Int32", "UInt32": "UInt32",
           "Int64": "Int64", "UInt64": "UInt64"}
_FLOATS = ("Real", "Float64", "Float32")


class FmuAdapter:
    """An FMU rig.

    Parameters
    ----------
    source : str or Path
        An ``.fmu`` file, or an FMU-rig file (TOML with an ``[fmu]`` table, see
        :mod:`hilqual.adapters.fmu_rig`).

    Raises
    ------
    FmuError
        The FMU or the FMU-rig file does not meet the contract (names file and problem).
    """

    kind = "fmu"
    runs_quiet = False

    def __init__(self, source: str | Path):
        self._source = str(source)
        path = Path(source)
        self.rig: FmuRig = fmu_rig_from_fmu(path) if path.suffix.lower() == ".fmu" else load_fmu_rig(path)
        self._parameters = self.rig.load_parameters()
        self._slave = None
        self._unzipped = None

    def __reduce__(self):
        # a worker process rebuilds the adapter from its file (ctypes handles do not pickle)
        return (FmuAdapter, (self._source,))

    @property
    def parameters(self):
        return self._parameters

    def quiet(self) -> None:
        """None: this rig cannot run quiet (an FMU's noise is its own), so H1 reads its record."""
        return None

    def describe(self) -> dict:
        """Name, description, the FMU (and FMU-rig file) with SHA-256, the outputs it provides."""
        info = {"kind": self.kind, "name": self.rig.name, "description": self.rig.description,
                "file": str(self.rig.fmu_path), "sha256": file_sha256(self.rig.fmu_path),
                "fmi_version": self.rig.fmi_version, "outputs": sorted(self.rig.outputs),
                "parameters_file": self._parameters.file}
        if self.rig.rig_file is not None:
            info["rig_file"] = str(self.rig.rig_file)
            info["rig_file_sha256"] = file_sha256(self.rig.rig_file)
        return info

    def sensor_full_scale(self) -> dict[str, float]:
        """Full scale [Pa] of the pressure columns the FMU-rig file states (else empty)."""
        return dict(self.rig.sensor_full_scale)

    # ------------------------------------------------------------------ run
    def run(self, experiment_id: str, scenario, seed: int) -> pd.DataFrame:
        """Co-simulate ``scenario`` against the FMU at the controller step (1 ms, p. 57).

        Raises
        ------
        FmuError
            A scenario the FMU cannot be driven with (a bench flow source; an environment
            while the FMU lacks one of :data:`ENVIRONMENT_MEASURED`).
        SimulationError
            An FMI call failed, or an output became non-finite.
        """
        if scenario.bench_flow_a is not None or scenario.bench_flow_b is not None:
            raise FmuError("a bench flow source (thesis Fig. 12) is a twin feature: an FMU rig "
                           "cannot be given one", file=str(self.rig.fmu_path), key=experiment_id)
        dt = self._parameters["timing.controller_step"]
        profile = command_profile(scenario, dt, self._parameters["supply.flow_reference"])
        env = scenario.environment
        if env is not None:
            missing = [c for c in ENVIRONMENT_MEASURED if c not in self.rig.outputs]
            if missing:
                raise FmuError(f"experiment {experiment_id} runs an environment, which reads "
                               f"{', '.join(missing)}: the FMU does not provide them",
                               file=str(self.rig.fmu_path))
        slave = self._instance()
        not_applied = self._initialise(slave, scenario, profile, seed)
        try:
            outputs, references, env_signals = _co_simulate(self.rig, slave, profile, env, dt)
        except FmuError:
            raise
        except SimulationError as exc:
            raise SimulationError(f"{self.rig.fmu_path}: {exc}") from None
        except Exception as exc:  # noqa: BLE001 - fmpy raises FMICallException or plain Exception
            raise SimulationError(f"{self.rig.fmu_path}: an FMI call failed: {exc}") from None
        finally:
            _free(slave)
        trace = _trace(self.rig, profile, outputs, references, env, env_signals)
        trace.attrs.update({"rig": self.rig.name, "rig_sha256": file_sha256(self.rig.fmu_path),
                            "seed": int(seed), "experiment": experiment_id,
                            "fmu_not_applied": not_applied})
        return trace

    def _instance(self):
        """The FMPy slave object (library loaded once per adapter, in this process)."""
        if self._slave is None:
            from fmpy import extract

            self._unzipped = tempfile.mkdtemp(prefix="hilqual-fmu-")
            weakref.finalize(self, shutil.rmtree, self._unzipped, True)
            extract(str(self.rig.fmu_path), unzipdir=self._unzipped)
            if self.rig.fmi_version == "2.0":
                from fmpy.fmi2 import FMU2Slave as Slave
            else:
                from fmpy.fmi3 import FMU3Slave as Slave
            self._slave = Slave(guid=self.rig.guid, unzipDirectory=self._unzipped,
                                modelIdentifier=self.rig.model_identifier, instanceName="hilqual")
        return self._slave

    def _initialise(self, slave, scenario, profile, seed: int) -> list[str]:
        """Instantiate, set start values and the first inputs, initialise; returns the
        scenario settings the FMU has no variable for (recorded in ``attrs``)."""
        rig = self.rig
        wanted = _start_settings(scenario, profile, seed, self._parameters)
        told = set(rig.parameters_in_fmu) | ({"supply_on"} if "supply_flow_m3_s" in rig.inputs else set())
        not_applied = [f"{role} = {value:g}" for role, (value, default) in wanted.items()
                       if role not in told and not _same(value, default)]
        if "pulse_compensation" not in rig.inputs and np.any(profile.pulse_compensation):
            not_applied.append("pulse compensation")
        try:
            slave.instantiate()
            if rig.fmi_version == "2.0":
                slave.setupExperiment(startTime=0.0)
            for variable, value in rig.start.values():
                _set(slave, variable, float(value))
            for role, variable in rig.parameters_in_fmu.items():
                if role in wanted:
                    _set(slave, variable, variable.to_si.inverse().apply(wanted[role][0]))
            for port in ("a", "b"):
                _set(slave, rig.inputs[f"mode_{port}"], float(profile.mode_code(port)))
            if rig.fmi_version == "2.0":
                slave.enterInitializationMode()
            else:
                slave.enterInitializationMode(startTime=0.0)
            slave.exitInitializationMode()
        except Exception as exc:  # noqa: BLE001
            _free(slave)
            raise SimulationError(f"{rig.fmu_path}: initialisation failed: {exc}") from None
        return not_applied


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def _start_settings(scenario, profile, seed: int, parameters) -> dict[str, tuple[float, float]]:
    """Optional parameters: role -> (value wanted [SI], the value that needs no saying)."""
    design = {"P1": 1.0, "P2": 2.0, "P3": 3.0}.get(scenario.pressure_design)
    if design is None:
        raise FmuError(f"unknown pressure controller {scenario.pressure_design!r} (P1, P2 or P3)",
                       key="setup.pressure_controller")
    env = scenario.environment
    held = env.initial_port_pressures() if env is not None else (0.0, 0.0)
    settings = {"pressure_design": (design, 3.0),
                "supply_on": (0.0 if scenario.supply == "off" else 1.0, 1.0),
                "seed": (float(seed), float(seed))}
    for index, port in enumerate(("a", "b")):
        setup = getattr(scenario, f"port_{port}")
        default = held[index] if setup.mode == "environment" else 0.0
        pressure = default if setup.initial_pressure is None else float(setup.initial_pressure)
        settings[f"initial_pressure_{port}_pa"] = (pressure, 0.0)
        settings[f"initial_speed_{port}_rad_s"] = (float(setup.initial_speed), 0.0)
    temperature = scenario.initial_temperature_c
    rig_temperature = parameters["thermal.initial_temperature"]
    settings["initial_temperature_c"] = (rig_temperature if temperature is None else float(temperature),
                                         rig_temperature)
    return settings


def _set(slave, variable, value: float) -> None:
    suffix = _ACCESS.get(variable.type)
    if suffix is None:
        raise FmuError(f"variable {variable.name!r} has type {variable.type}, which hilqual "
                       "cannot set (use a floating-point, integer or Boolean variable)")
    if suffix == "Boolean":
        getattr(slave, "setBoolean")([variable.value_reference], [bool(value)])
    elif variable.type in _FLOATS:
        getattr(slave, "set" + suffix)([variable.value_reference], [float(value)])
    else:
        getattr(slave, "set" + suffix)([variable.value_reference], [int(round(value))])


def _free(slave) -> None:
    """End an instance, whatever state it is in."""
    for call in ("terminate", "freeInstance"):
        try:
            getattr(slave, call)()
        except Exception:  # noqa: BLE001 - best effort after a failure
            pass


def _reader(slave, variables):
    """A function returning the current values of ``variables`` as one float array."""
    groups: dict[str, list[tuple[int, int]]] = {}
    for i, variable in enumerate(variables):
        suffix = _ACCESS.get(variable.type)
        if suffix is None:
            raise FmuError(f"output {variable.name!r} has type {variable.type}, which hilqual cannot read")
        groups.setdefault(suffix, []).append((i, variable.value_reference))
    calls = [(getattr(slave, "get" + suffix), [i for i, _ in pairs], [vr for _, vr in pairs])
             for suffix, pairs in groups.items()]
    values = np.empty(len(variables))

    def read() -> np.ndarray:
        for getter, index, references in calls:
            values[index] = getter(references)
        return values

    return read


def _input_plan(rig: FmuRig, profile, references) -> list[tuple]:
    """(variable, per-step series [SI], SI -> FMU conversion) of every input set each step."""
    valve = rig.inputs["valve_cmd_v"]
    plan = [(valve, profile.valve_cmd_v, valve.to_si.inverse())]
    for role, series in (("pulse_compensation", profile.pulse_compensation),
                         ("supply_flow_m3_s", profile.supply_flow_m3_s)):
        if role in rig.inputs:
            plan.append((rig.inputs[role], series, rig.inputs[role].to_si.inverse()))
    for port in ("a", "b"):
        variable = rig.inputs[f"ref_{port}"]
        plan.append((variable, references[port], variable.mode_units[profile.modes[port]].inverse()))
    return plan


class _HarnessEnvironment:
    """The environment stepped between FMU steps (docs/CONTRACTS.md "Environment step")."""

    def __init__(self, env, columns: list[str], scale, offset, n: int):
        self.kind, self.params = int(env.kind), np.asarray(env.params_array(), float)
        self.state = np.asarray(env.initial_state(), float).copy()
        index = [columns.index(c) for c in ENVIRONMENT_MEASURED]
        self.index, self.scale, self.offset = index, scale[index], offset[index]
        self.out, self.measured = np.zeros(MAX_SIGNALS), np.zeros(5)
        self.signals = np.empty((n, len(env.signal_names)))

    def step(self, k: int, y: np.ndarray, valve_cmd_v: float, dt: float) -> np.ndarray:
        """Step k from the raw outputs ``y``; returns ``out`` (references first)."""
        self.measured[:4] = self.scale * y[self.index] + self.offset
        self.measured[4] = valve_cmd_v
        environment_step(self.kind, self.params, self.state, self.measured, self.out, dt)
        self.signals[k] = self.out[2:2 + self.signals.shape[1]]
        return self.out


def _co_simulate(rig: FmuRig, slave, profile, env, dt: float):
    """The step loop of the module docstring: (outputs [SI], references [SI], env signals)."""
    columns = list(rig.outputs)
    read = _reader(slave, [rig.outputs[c] for c in columns])
    scale = np.array([rig.outputs[c].to_si.scale for c in columns])
    offset = np.array([rig.outputs[c].to_si.offset for c in columns])
    n = profile.samples
    raw = np.empty((n, len(columns)))
    references = {port: profile.references[port].copy() for port in ("a", "b")}
    plan = _input_plan(rig, profile, references)
    floats = [item for item in plan if item[0].type in _FLOATS]
    others = [item for item in plan if item[0].type not in _FLOATS]
    set_floats = getattr(slave, "setReal" if rig.fmi_version == "2.0" else "setFloat64")
    float_refs = [variable.value_reference for variable, _, _ in floats]
    harness = None if env is None else _HarnessEnvironment(env, columns, scale, offset, n)
    env_ports = [(0 if port == "a" else 1, references[port]) for port in profile.environment_ports]
    for k in range(n):
        raw[k] = y = read()
        if harness is not None:
            out = harness.step(k, y, profile.valve_cmd_v[k], dt)
            for index, series in env_ports:
                series[k] = out[index]
        set_floats(float_refs, [_finite(conv.apply(series[k])) for _, series, conv in floats])
        for variable, series, conv in others:
            _set(slave, variable, _finite(conv.apply(series[k])))
        slave.doStep(k * dt, dt)
    outputs = {c: scale[j] * raw[:, j] + offset[j] for j, c in enumerate(columns)}
    _check_outputs(outputs, dt)
    return outputs, references, None if harness is None else harness.signals


def _check_outputs(outputs: dict, dt: float) -> None:
    bad = [c for c, v in outputs.items() if not np.all(np.isfinite(v))]
    if bad:
        first = min(int(np.flatnonzero(~np.isfinite(outputs[c]))[0]) for c in bad)
        raise SimulationError(f"output {bad[0]} is not finite from t = {first * dt:.3f} s")


def _finite(value: float) -> float:
    """An input the FMU is sent: NaN (an off port's reference) is sent as 0."""
    return value if math.isfinite(value) else 0.0


def _trace(rig: FmuRig, profile, outputs, references, env, env_signals) -> pd.DataFrame:
    """Columns in the order of TRACE_COLUMNS, then ``env_*``; absent ones left out."""
    columns = {"time_s": profile.time_s, "valve_cmd_v": profile.valve_cmd_v, **outputs}
    for port in ("a", "b"):
        columns.update(reference_columns(port, profile.modes[port], references[port]))
    ordered = {name: columns[name] for name in TRACE_COLUMNS if name in columns}
    if env is not None:
        for j, name in enumerate(env.signal_names):
            ordered[f"env_{name}"] = env_signals[:, j]
    return pd.DataFrame(ordered)
