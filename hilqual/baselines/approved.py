"""Approved traces: the compared signals of an approved run's traces, the baselines of later runs.

``hilqual approve RUN_DIR`` keeps, for each trace of the run (one per experiment, one per
sweep point), ``<approved>/<rig>/<name>.parquet`` (:func:`approved_traces_dir`): ``time_s`` and
the signals the experiment compares (its ``trace_baseline`` in results.json), each float32
where float32's rounding is far below the tube's value tolerance
(:func:`hilqual.baselines.tolerances.fits_float32`), float64 otherwise; the run trace's
metadata (units, the run's identity) goes with it.  Files of traces the run does not have
are removed, so the folder holds exactly the approved run's baselines.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from hilqual.baselines.tolerances import BaselineSpec, fits_float32
from hilqual.columns import TIME_COLUMN
from hilqual.paths import APPROVED_DIR

__all__ = ["approved_traces_dir", "approved_trace_path", "run_traces", "write_approved_traces",
           "APPROVED_LEVEL"]

#: zstd level of an approved trace: written once per approval, kept in the repository
APPROVED_LEVEL = 19


def approved_traces_dir(rig_name: str, directory: Path | None = None) -> Path:
    """The folder of a rig's approved traces (beside its approved verdicts ``<rig>.json``)."""
    return Path(directory or APPROVED_DIR) / rig_name


def approved_trace_path(folder: Path, name: str) -> Path:
    return Path(folder) / f"{name}.parquet"


def run_traces(document: dict, run_dir: Path) -> list[tuple[dict, str, Path, BaselineSpec]]:
    """``(experiment entry, trace name, trace file, spec)`` of every trace of a results.json
    whose experiment compares signals (``trace_baseline``), in catalogue order."""
    found = []
    for exp in document.get("experiments", []):
        recorded = exp.get("trace_baseline")
        if not isinstance(recorded, dict) or not recorded.get("signals"):
            continue
        spec = BaselineSpec.from_dict(recorded)
        for relative in exp.get("traces") or [exp.get("trace")]:
            if relative:
                path = Path(run_dir) / relative
                found.append((exp, path.stem, path, spec))
    return found


def write_approved_traces(document: dict, run_dir: Path, folder: Path) -> dict[str, dict]:
    """Write the approved traces of a run into ``folder``; ``{name: {"file", "sha256",
    "signals", "float32"}}`` of what was written.  Stale files are removed afterwards -- unless
    the run recorded no ``trace_baseline`` at all (a results.json older than trace baselines):
    then nothing is written or removed.

    Raises
    ------
    TraceError
        A run trace that cannot be read (nothing is removed then).
    """
    from hilqual.tracefile import read_trace_file, trace_file_metadata, write_trace_file

    written: dict[str, dict] = {}
    if not any("trace_baseline" in e for e in document.get("experiments", [])):
        return written
    for _exp, name, path, spec in run_traces(document, run_dir):
        frame = read_trace_file(path, spec.signals)
        signals = [s for s in spec.signals if s in frame.columns]
        narrow = [s for s in signals
                  if fits_float32(frame[s].to_numpy(), spec.value_tolerance(s, frame[s]))]
        target = approved_trace_path(folder, name)
        write_trace_file(frame[[TIME_COLUMN, *signals]], target,
                         identity=trace_file_metadata(path).get("identity") or {},
                         float32=narrow, level=APPROVED_LEVEL)
        written[name] = {"file": target.name,
                         "sha256": hashlib.sha256(target.read_bytes()).hexdigest(),
                         "signals": signals, "float32": narrow}
    for stale in sorted(Path(folder).glob("*.parquet")) if Path(folder).is_dir() else []:
        if stale.stem not in written:
            stale.unlink()
    return written
