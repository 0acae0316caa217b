"""The git commit of the code that ran (provenance of a run's results)."""

from __future__ import annotations

import subprocess
from pathlib import Path

__all__ = ["git_commit"]


def git_commit(where: Path | None = None) -> str:
    """The short commit of the git checkout holding ``where`` (default: this package), with
    ``+dirty`` when the checkout has uncommitted changes to tracked files; "" when unknown (an
    installed wheel, no git)."""
    where = Path(__file__).resolve().parent if where is None else Path(where)
    try:
        out = subprocess.run(["git", "-C", str(where), "rev-parse", "--short=12", "HEAD"],
                             capture_output=True, text=True, timeout=5, check=False)
        if out.returncode != 0:
            return ""
        dirty = subprocess.run(["git", "-C", str(where), "status", "--porcelain",
                                "--untracked-files=no"],
                               capture_output=True, text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):
        return ""
    return out.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
