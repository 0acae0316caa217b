"""A real rig's recorded runs as a rig adapter (``--rig traces:DIR``).

The folder holds one recording per experiment (per sweep point: ``<id>_p<k>``), saved as
``<name>.csv``, ``<name>.parquet`` or ``<name>.mat`` -- the names the ``manifest.json`` of
``hilqual stimuli export`` gives -- and read with the readers of ``hilqual analyze``
(:func:`hilqual.traceio.read_trace`).  Stimulus files (``*.stimulus.csv|mat``) are ignored.

When the folder holds a ``manifest.json``, its ``record.columns`` say which columns each
experiment needs and their units (SI unless edited; any other unit is converted to SI
with pint), and ``sensor_full_scale`` (optional, added by the lab:
``{"pressure_a_pa": "3000 psi"}``) gives the transducer ranges.

A recording must start at t = 0 (the stimulus's first sample, within half a sample), be
sampled at 1 kHz (median period within 1 %), cover the experiment's duration (a shorter
one is *truncated*), have a strictly increasing time, and hold finite numbers in the
columns the manifest lists (without a manifest: no column partly NaN; an all-NaN column is
a reference that does not apply, as the twin writes them).  Otherwise the run is a
:class:`~hilqual.errors.TraceError` naming the file -- that experiment's error verdict;
the others run.  Rows after the duration are dropped.  Command columns the recording
lacks (``valve_cmd_v`` and the references of ports not driven by an environment) are
filled from the scenario, which is what the target replayed; ``attrs["from_stimulus"]``
lists them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hilqual.adapters.base import (AdapterBase, column_unit, command_profile, file_sha256,
                                   reference_columns)
from hilqual.adapters.fmu_rig import Conversion
from hilqual.adapters.stimuli import MANIFEST_NAME, SAMPLE_RATE_HZ
from hilqual.errors import InputError, TraceError
from hilqual.fileio import not_a_regular_file, read_json
from hilqual.traceio import read_trace

__all__ = ["RecordedAdapter", "TraceFolderError", "recording_files"]

_SUFFIXES = (".csv", ".parquet", ".mat")
RATE_RTOL = 0.01  # [1] a logger's clock may be off by a little, not by a sample in a hundred


class TraceFolderError(InputError):
    """A trace folder that cannot be used at all (not a folder, no recordings, bad manifest)."""


def recording_files(directory: Path) -> dict[str, Path]:
    """Recordings in ``directory`` by name (file stem), stimulus files left out."""
    found = {}
    for path in sorted(directory.iterdir()):
        if path.suffix.lower() in _SUFFIXES and not path.name.endswith((".stimulus.csv", ".stimulus.mat")):
            found.setdefault(path.stem, []).append(path)
    return found


class RecordedAdapter(AdapterBase):
    """Recorded runs of a real rig in ``directory`` (see the module docstring).

    Parameters
    ----------
    directory : str or Path
    parameters : hilqual.rig.RigParameters, optional
        Rig-file values of the harness side (controller step, torque limit ...); default
        the thesis rig.

    Raises
    ------
    TraceFolderError
        Not a folder, no recording in it, or an unreadable manifest.
    """

    kind = "recorded"
    draws_noise = False  # a recording is what it is: one seed

    def __init__(self, directory: str | Path, parameters=None):
        self.directory = Path(directory)
        if not self.directory.is_dir():
            raise TraceFolderError("no such trace folder", file=str(self.directory))
        self._recordings = recording_files(self.directory)
        if not self._recordings:
            raise TraceFolderError("no recordings in the trace folder: save each run as "
                                   "<experiment id>.csv, .parquet or .mat (see the manifest of "
                                   "'hilqual stimuli export')", file=str(self.directory))
        for path in (p for paths in self._recordings.values() for p in paths):
            if not_a_regular_file(path):  # a FIFO would be waited on when its task reads it
                raise TraceFolderError(not_a_regular_file(path), file=str(path))
        self._manifest = _read_manifest(self.directory / MANIFEST_NAME)
        if parameters is None:
            from hilqual.rig import load_rig

            parameters = load_rig()
        self._parameters = parameters

    def __reduce__(self):
        # RigParameters hold mapping proxies, which do not pickle: rebuild from the file
        return (_rebuild, (str(self.directory), self._parameters.file))

    @property
    def parameters(self):
        return self._parameters

    def baseline_sha256(self) -> str:
        """The manifest's hash and every recording's (name and SHA-256)."""
        import hashlib

        described = self.describe()
        digest = hashlib.sha256(described.get("sha256", "").encode())
        for name, entry in sorted(described.get("traces", {}).items()):
            digest.update(f"{name}:{entry['sha256']}".encode())
        return digest.hexdigest()

    def describe(self) -> dict:
        """Name ``recorded runs from DIR``, the folder, its manifest's hash, and every
        recording's file with its SHA-256 (``traces``: name -> {file, sha256})."""
        manifest = self.directory / MANIFEST_NAME
        return {"kind": self.kind, "name": f"recorded runs from {self.directory}",
                "description": "traces recorded on a real rig",
                "file": str(self.directory),
                "sha256": file_sha256(manifest) if manifest.is_file() else "",
                "traces": {name: {"file": str(paths[0]), "sha256": file_sha256(paths[0])}
                           for name, paths in self._recordings.items()}}

    def sensor_full_scale(self) -> dict[str, float]:
        """Full scale [Pa] of the pressure columns from the manifest's ``sensor_full_scale``."""
        from hilqual.units import parse_quantity

        table = (self._manifest or {}).get("sensor_full_scale", {})
        return {column: parse_quantity(text, "Pa", file=str(self.directory / MANIFEST_NAME),
                                       key=f"sensor_full_scale.{column}")
                for column, text in table.items()}

    def run(self, experiment_id: str, scenario, seed: int) -> pd.DataFrame:
        """The recording of ``experiment_id``, checked against ``scenario`` (its duration
        and commands); ``seed`` is not used (a recording is what it is).

        Raises
        ------
        TraceError
            Missing, ambiguous, unreadable, truncated or NaN-holding recording, or a bad
            time column; names the file.
        """
        path = self._path(experiment_id)
        frame = read_trace(path)
        record = self._record_columns(experiment_id)
        frame = _to_si(frame, record, path)
        dt = self._parameters["timing.controller_step"]
        frame = _check_timing(frame, scenario.duration_s, dt, path)
        _check_finite(frame, record, path)
        frame, filled = _fill_commands(frame, scenario, dt, self._parameters)
        frame.attrs.update({"rig": f"recorded runs from {self.directory}", "trace_file": str(path),
                            "trace_sha256": file_sha256(path), "experiment": experiment_id,
                            "from_stimulus": filled})
        return frame

    def _path(self, name: str) -> Path:
        paths = self._recordings.get(name, [])
        if len(paths) > 1:
            raise TraceError(f"two recordings of {name} ({', '.join(p.name for p in paths)}): "
                             "keep one", file=str(paths[0]))
        if not paths:
            raise TraceError(f"no recording of {name}: save it as {name}.csv, {name}.parquet "
                             f"or {name}.mat",
                             file=str(self.directory / f"{name}.csv"))
        return paths[0]

    def _record_columns(self, name: str) -> dict[str, str] | None:
        if self._manifest is None:
            return None
        for entry in self._manifest.get("experiments", []):
            if entry.get("name") == name:
                return dict(entry.get("record", {}).get("columns", {}))
        return None


def _rebuild(directory: str, parameters_file: str) -> "RecordedAdapter":
    from hilqual.rig import load_rig

    return RecordedAdapter(directory, load_rig(parameters_file))


def _read_manifest(path: Path) -> dict | None:
    if not path.exists() and not path.is_symlink():
        return None
    try:
        manifest = read_json(path)
    except (OSError, ValueError) as exc:
        raise TraceFolderError(f"cannot read the manifest: {exc}", file=str(path)) from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("experiments"), list):
        raise TraceFolderError("not a manifest of 'hilqual stimuli export' (no experiments list)",
                               file=str(path), key="experiments")
    return manifest


def _to_si(frame: pd.DataFrame, record: dict | None, path: Path) -> pd.DataFrame:
    """Columns the manifest states in a unit other than SI, converted (pint)."""
    if not record:
        return frame
    frame = frame.copy()
    for column, unit in record.items():
        if column not in frame.columns:
            continue
        try:
            target = column_unit(column)
            conversion = Conversion.between(unit, target)
        except Exception:  # noqa: BLE001 - pint raises several kinds
            raise TraceError(f"the manifest's unit {unit!r} is not a unit of {column}",
                             file=str(path), key=column) from None
        if conversion != Conversion():
            frame[column] = conversion.apply(frame[column].to_numpy(dtype=float))
    return frame


def _check_timing(frame: pd.DataFrame, duration: float, dt: float, path: Path) -> pd.DataFrame:
    """Start at 0, 1 kHz, covering ``duration``; rows after it dropped."""
    t = frame["time_s"].to_numpy(dtype=float)
    period = float(np.median(np.diff(t)))
    if abs(period - dt) > RATE_RTOL * dt:
        raise TraceError(f"sampled every {period * 1e3:.4g} ms ({1.0 / period:.5g} Hz): record "
                         f"at {SAMPLE_RATE_HZ:g} Hz", file=str(path), key="time_s")
    if abs(t[0]) > 0.5 * dt:
        raise TraceError(f"starts at t = {t[0]:g} s: the recording must start with the stimulus "
                         "at t = 0 s", file=str(path), key="time_s")
    n = int(round(duration / dt))
    last = (n - 1) * dt
    if t[-1] < last - 0.5 * dt:
        raise TraceError(f"truncated: ends at t = {t[-1]:g} s, the experiment lasts {duration:g} s "
                         f"(last sample at {last:g} s)", file=str(path), key="time_s")
    keep = t <= last + 0.5 * dt
    return frame.loc[keep].reset_index(drop=True)


def _check_finite(frame: pd.DataFrame, record: dict | None, path: Path) -> None:
    if record:
        names = [c for c in record if c in frame.columns]
        partial_only = False
    else:
        names = [c for c in frame.columns if pd.api.types.is_numeric_dtype(frame[c])]
        partial_only = True
    for name in names:
        values = frame[name].to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size and not (partial_only and bad.size == values.size):
            raise TraceError(f"has {bad.size} NaN or infinite value(s), first at t = "
                             f"{frame['time_s'].iloc[bad[0]]:g} s (row {bad[0]})",
                             file=str(path), key=name)


def _fill_commands(frame: pd.DataFrame, scenario, dt: float, parameters) -> tuple[pd.DataFrame, list]:
    """Add the command columns the recording lacks from the scenario (what was replayed)."""
    profile = command_profile(scenario, dt, parameters["supply.flow_reference"])
    n = min(len(frame), profile.samples)
    commands = {"valve_cmd_v": profile.valve_cmd_v}
    for port in ("a", "b"):
        if port not in profile.environment_ports:
            commands.update(reference_columns(port, profile.modes[port], profile.references[port]))
    filled = [name for name in commands if name not in frame.columns]
    if not filled:
        return frame, []
    frame = frame.iloc[:n].copy()
    for name in filled:
        frame[name] = commands[name][:n]
    return frame, filled
