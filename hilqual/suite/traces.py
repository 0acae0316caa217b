"""A run's trace files: the one writer the run path calls (every task's trace, the quiet
re-run's too) and what each file records of the run that wrote it."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any, Mapping

__all__ = ["write_trace", "trace_identity"]


def write_trace(trace, path: str | Path, identity: Mapping[str, Any] | None = None, *,
                no_links: bool = False) -> None:
    """Write a run's trace: Parquet or CSV by the path's suffix (:mod:`hilqual.tracefile`:
    ``time_s`` first; Parquet exact with each column's unit and ``identity`` -- the run,
    experiment, point and seed -- in its metadata, CSV at 7 significant digits), through
    :func:`hilqual.fileio.atomic_file`: a kill or a full disk leaves the old file or none
    (``no_links``: ``path`` was resolved when the run was planned, and no folder on the way
    to it may have become a symbolic link since)."""
    from hilqual.tracefile import write_trace_file

    write_trace_file(trace, path, identity=identity, no_links=no_links)


def trace_identity(task) -> dict[str, Any]:
    """What a task's trace file records of the run that wrote it (:mod:`hilqual.tracefile`):
    ``task`` is a :class:`hilqual.suite.runner.Task`; ``experiment_sha256`` hashes its
    experiment file's bytes (a trace is compared only with one of the same file)."""
    from hilqual import __version__

    digest = hashlib.sha256(Path(task.source).read_bytes()).hexdigest()
    return {"run_id": task.run_id, "experiment": task.experiment_id, "name": task.name,
            "experiment_sha256": digest, "quiet": task.quiet,
            "point": task.point, "point_values": dict(task.point_values), "seed": task.seed,
            "run_seed": task.run_seed, "rig": task.rig_path,
            "rig_overrides": dict(task.rig_overrides),
            "experiment_overrides": dict(task.experiment_overrides),
            "hilqual_version": __version__}
