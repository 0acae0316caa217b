"""Writing files so that no reader ever sees half of one.

Every output file of hilqual (results.json, junit.xml, traces, reports, approved verdicts,
caches) is written to a unique temporary file in the same folder, flushed and fsynced, then
renamed over the destination: an interruption, a kill or a full disk leaves the old file or
none, never a truncated one, and a symlink placed at the destination is replaced, not
followed.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["write_atomic"]


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to a unique temporary file next to ``path``, fsync it, rename it into place.

    The temporary name is made by ``mkstemp`` (``O_EXCL``: never a file or link that was
    there before) and the rename replaces ``path`` itself, so a symlink placed at ``path``
    is replaced, not followed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; results are for everyone to read
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
