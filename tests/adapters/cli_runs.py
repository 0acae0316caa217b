"""The end-to-end tests' helpers: the ``hilqual`` command line and pytest each in a process
of its own (as a user runs them), and small catalogues copied from the bundled one."""

from __future__ import annotations

import hashlib
import subprocess
from pathlib import Path

from cliserver import hilqual, pytest

__all__ = ["hilqual_cli", "pytest_cli", "copy_catalogue", "sha256", "listing", "save_recording"]

#: one run of a small catalogue takes seconds; this only stops a hung process
TIMEOUT_S = 600


def hilqual_cli(*args, cwd) -> subprocess.CompletedProcess:
    """``hilqual ARGS`` in ``cwd``, in a process of its own (:mod:`cliserver`)."""
    return hilqual(*args, cwd=cwd, timeout=TIMEOUT_S)


def pytest_cli(*args, cwd) -> subprocess.CompletedProcess:
    """``pytest ARGS`` in ``cwd`` (no cache folder written; the plugin by its entry point), in a
    process of its own (:mod:`cliserver`)."""
    return pytest("-p", "no:cacheprovider", *args, cwd=cwd, timeout=TIMEOUT_S)


def copy_catalogue(source: Path, folder: Path, ids, edits: dict | None = None) -> Path:
    """``folder`` with the experiment files ``ids`` of ``source``; ``edits`` maps a new file's
    id to (the id it copies, a function of the file's text)."""
    folder.mkdir(parents=True, exist_ok=True)
    for experiment_id in ids:
        (folder / f"{experiment_id}.toml").write_bytes((source / f"{experiment_id}.toml").read_bytes())
    for new_id, (old_id, change) in (edits or {}).items():
        text = (source / f"{old_id}.toml").read_text(encoding="utf-8")
        text = change(text.replace(f'id = "{old_id}"', f'id = "{new_id}"', 1))
        (folder / f"{new_id}.toml").write_text(text, encoding="utf-8")
    return folder


def save_recording(frame, path: Path) -> None:
    """A recorded trace as a lab writes it: MATLAB .mat (one column vector per signal),
    Parquet (pandas, no hilqual metadata) or CSV."""
    if path.suffix == ".mat":
        import scipy.io

        scipy.io.savemat(path, {c: frame[c].to_numpy() for c in frame.columns}, oned_as="column")
    elif path.suffix == ".parquet":
        frame.to_parquet(path, index=False)
    else:
        frame.to_csv(path, index=False, float_format="%.12g")


def sha256(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def listing(folder: Path) -> set[str]:
    """Every path under ``folder``, relative to it (what a run may have written)."""
    return {str(p.relative_to(folder)) for p in Path(folder).rglob("*")}
