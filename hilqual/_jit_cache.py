"""Where numba keeps hilqual's compiled code, keyed by the package's own source.

numba's ``cache=True`` checks only the timestamp of the file that holds the decorated
function, not of the functions it calls in other modules, so after an edit or an upgrade a
cached engine could run stale code.  The cache therefore lives in a folder named after a hash
of every compiled module of the package: any change to them compiles afresh.  Override the
location with ``HILQUAL_CACHE_DIR``.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["configure_jit_cache", "cache_root", "source_hash"]

_COMPILED_PACKAGES = ("rig", "environments", "servovalve")


def cache_root() -> Path:
    """hilqual's cache folder (``$HILQUAL_CACHE_DIR`` or ``~/.cache/hilqual``)."""
    env = os.environ.get("HILQUAL_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "hilqual"


def source_hash() -> str:
    """Hash of the compiled models' source (hilqual/rig, environments, servovalve) [16 hex]."""
    return _source_hash()


def _source_hash() -> str:
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for package in _COMPILED_PACKAGES:
        for path in sorted((here / package).glob("*.py")):
            digest.update(path.name.encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def configure_jit_cache() -> None:
    """Point numba's cache at a folder keyed by the source hash (before anything compiles)."""
    import numba

    folder = cache_root() / f"numba-{_source_hash()}"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:  # read-only home: numba falls back to its default locator
        return
    numba.config.CACHE_DIR = str(folder)
