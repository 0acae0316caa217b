"""Command profiles for a real rig: what to replay on the target and what to record.

``hilqual stimuli export DIR`` writes, for each experiment of the catalogue (and each
sweep point, named ``<id>_p<k>`` as the runner names its traces):

- ``<name>.stimulus.csv``: the commands at 1 kHz, ``time_s`` first (columns of
  :meth:`hilqual.adapters.base.CommandProfile.table`: ``valve_cmd_v``, ``mode_a``,
  ``mode_b``, ``ref_a``, ``ref_b``, the ``ref_pressure_x_pa`` / ``ref_speed_x_rad_s``
  columns, ``pulse_compensation``, ``supply_flow_m3_s``; SI);
- ``<name>.stimulus.mat`` (:func:`scipy.io.savemat`, MATLAB v5): the same columns as named
  column vectors, and ``stimulus``, a Simulink *structure with time* for a From Workspace
  block (``stimulus.time``, ``stimulus.signals.values`` with one column per name of
  ``stimulus_labels``, ``stimulus.signals.dimensions``);
- ``manifest.json``: per experiment the stimulus files and their SHA-256, the setup the
  target must apply (port modes, initial pressures, supply, pressure controller), what to
  record (the columns its metrics read, at 1 kHz, with their units: SI unless the manifest
  is edited to say otherwise) and the file name to save the recording under
  (``<name>.csv`` or ``<name>.mat``); for an environment experiment, that the environment
  must run on the real target, with its parameters.

Environment ports have no precomputed reference (NaN in ``ref_x``): the environment
computes it online from the measured pressures and speeds.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hilqual import __version__
from hilqual.adapters.base import CommandProfile, column_unit, command_profile, file_sha256
from hilqual.catalogue.loader import load_catalogue, load_experiment, sweep_points
from hilqual.errors import InputError
from hilqual.rig import load_rig

__all__ = ["StimulusTask", "recorded_columns", "plan_stimuli", "export_stimuli",
           "MANIFEST_NAME", "SAMPLE_RATE_HZ"]

MANIFEST_NAME = "manifest.json"
SAMPLE_RATE_HZ = 1000.0  # thesis p. 57: the controller and the simulation step at 1 ms


@dataclass(frozen=True)
class StimulusTask:
    """One experiment at one sweep point: its name, spec, rig and scenario."""

    name: str
    experiment: object
    rig: object
    scenario: object


def recorded_columns(experiment) -> tuple[str, ...]:
    """The trace columns an experiment's ``[[metrics]]`` read, ``time_s`` first.

    Inputs, outputs, the ``columns`` and ``minus`` options of each metric, and
    ``env_moment_arm_m`` for an ``emulation`` metric read ``at`` a time
    (:mod:`hilqual.qualify.measure`).
    """
    names = ["time_s"]
    for spec in experiment.metrics:
        options = dict(spec.options)
        if "of" in options or spec.kind == "rig_parameter":
            continue  # computed from other metrics or from the rig file: no trace column
        if spec.kind == "emulation":
            wanted = ["env_moment_arm_m"] if "at" in options else []
        else:
            wanted = [spec.input, spec.output, *options.get("columns", []), options.get("minus")]
        for name in wanted:
            if isinstance(name, str) and name not in names:
                names.append(name)
    return tuple(names)


def plan_stimuli(catalogue_dir: str | Path, *, pattern: str | None = None,
                 rig: str | Path | None = None) -> list[StimulusTask]:
    """Every selected experiment and sweep point with its scenario (validated, nothing written).

    Raises
    ------
    InputError
        A bad catalogue, rig or experiment; no experiment matching ``pattern``.
    """
    from hilqual.catalogue.scenario import build_scenario

    catalogue = load_catalogue(catalogue_dir)
    chosen = catalogue.select(pattern)
    if not chosen:
        raise InputError(f"no experiment matches {pattern!r} (experiments: "
                         f"{', '.join(catalogue.ids())})", file=str(catalogue.directory), key="-k")
    tasks = []
    for experiment in chosen:
        points = sweep_points(experiment)
        for k, point in enumerate(points):
            spec = load_experiment(experiment.source, overrides=point) if point else experiment
            point_rig = {key[4:]: v for key, v in point.items() if key.startswith("rig.")}
            rig_parameters = load_rig(rig or spec.rig_path, point_rig or None)
            name = experiment.id if len(points) == 1 else f"{experiment.id}_p{k}"
            tasks.append(StimulusTask(name, spec, rig_parameters, build_scenario(spec, rig_parameters)))
    return tasks


def _profile(task: StimulusTask) -> CommandProfile:
    return command_profile(task.scenario, task.rig["timing.controller_step"],
                           task.rig["supply.flow_reference"])


def _write_csv(table, path: Path) -> None:
    np.savetxt(path, table.to_numpy(dtype=float), fmt="%.10g", delimiter=",",
               header=",".join(table.columns), comments="")


def _write_mat(table, path: Path) -> None:
    labels = [c for c in table.columns if c != "time_s"]
    values = table[labels].to_numpy(dtype=float)
    content = {name: table[name].to_numpy(dtype=float).reshape(-1, 1) for name in table.columns}
    content["stimulus"] = {"time": table["time_s"].to_numpy(dtype=float).reshape(-1, 1),
                           "signals": {"values": values, "dimensions": float(len(labels))}}
    content["stimulus_labels"] = np.array(labels, dtype=object).reshape(1, -1)
    import scipy.io  # here: only this file format needs it

    scipy.io.savemat(path, content, do_compression=True, oned_as="column")


def _setup(task: StimulusTask, profile: CommandProfile) -> dict:
    scenario = task.scenario
    env = scenario.environment
    held = env.initial_port_pressures() if env is not None else (0.0, 0.0)
    ports = {}
    for index, port in enumerate(("a", "b")):
        setup = getattr(scenario, f"port_{port}")
        initial = setup.initial_pressure
        if initial is None:
            initial = held[index] if setup.mode == "environment" else 0.0
        ports[port] = {"mode": profile.modes[port], "mode_code": profile.mode_code(port),
                       "reference_from": "environment" if port in profile.environment_ports
                       else "stimulus", "initial_pressure_pa": float(initial),
                       "initial_speed_rad_s": float(setup.initial_speed)}
    temperature = scenario.initial_temperature_c
    return {"ports": ports, "pressure_controller": scenario.pressure_design,
            "supply": scenario.supply,
            "pulse_compensation": bool(np.any(profile.pulse_compensation)),
            "initial_oil_temperature_c": (task.rig["thermal.initial_temperature"]
                                          if temperature is None else float(temperature))}


def _environment(task: StimulusTask) -> dict | None:
    env = task.scenario.environment
    if env is None:
        return None
    spec = task.experiment.environment
    return {
        "kind": spec.kind, "runs_on": "target",
        "note": ("the environment must run on the real target, between the controller's 1 ms "
                 "steps, from the measured pressures and speeds (docs/CONTRACTS.md "
                 "'Environment step'); the stimulus holds no reference for its ports"),
        "port_modes": {"a": env.port_modes.a, "b": env.port_modes.b},
        "parameters": {key: {"value": str(env.wording.get(key, "")), "si": float(value),
                             "source": env.sources.get(key, "")}
                       for key, value in env.values.items()},
        "signals": [f"env_{name}" for name in env.signal_names],
    }


def _entry(task: StimulusTask, profile: CommandProfile, files: dict) -> dict:
    experiment = task.experiment
    columns = recorded_columns(experiment)
    return {
        "name": task.name, "id": experiment.id, "title": experiment.title,
        "figures": list(experiment.figures), "duration_s": float(task.scenario.duration_s),
        "samples": profile.samples, "stimulus": files, "setup": _setup(task, profile),
        "record": {"file": f"{task.name}.csv", "or": f"{task.name}.mat",
                   "sample_rate_hz": SAMPLE_RATE_HZ,
                   "columns": {name: column_unit(name) for name in columns}},
        "environment": _environment(task),
    }


def export_stimuli(directory: str | Path, *, catalogue_dir: str | Path,
                   pattern: str | None = None, rig: str | Path | None = None) -> Path:
    """Write the stimuli and ``manifest.json`` of the selected experiments into ``directory``.

    Everything is validated and built first, then written into a temporary folder beside
    ``directory`` and moved in, the manifest last: a bad catalogue writes nothing.

    Returns
    -------
    Path
        The manifest.
    """
    tasks = plan_stimuli(catalogue_dir, pattern=pattern, rig=rig)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".hilqual-stimuli-", dir=directory))
    try:
        entries = []
        for task in tasks:
            profile = _profile(task)
            table = profile.table()
            files = {}
            for suffix, writer in (("csv", _write_csv), ("mat", _write_mat)):
                name = f"{task.name}.stimulus.{suffix}"
                writer(table, staging / name)
                files[suffix] = name
                files[f"{suffix}_sha256"] = file_sha256(staging / name)
            entries.append(_entry(task, profile, files))
        manifest = {"schema": 1, "hilqual_version": __version__, "sample_rate_hz": SAMPLE_RATE_HZ,
                    "time_column": "time_s",
                    "mode_codes": {"off": 0, "torque": 1, "speed": 2, "pressure": 3},
                    "units": ("SI (docs/CONTRACTS.md): each record column states its unit; "
                              "edit it if the recording is saved in another unit"),
                    "experiments": entries}
        (staging / MANIFEST_NAME).write_text(json.dumps(manifest, indent=1, allow_nan=False,
                                                        default=_json_default) + "\n", encoding="utf-8")
        for path in sorted(staging.iterdir(), key=lambda p: p.name == MANIFEST_NAME):
            os.replace(path, directory / path.name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return directory / MANIFEST_NAME


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        number = float(value)
        return number if math.isfinite(number) else None
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")
