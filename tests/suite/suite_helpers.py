"""Helpers the suite tests import by a name no other test folder uses (pytest prepend mode)."""

import os
import subprocess
import sys
from pathlib import Path

#: the small test catalogues and figure files of the suite tests
DATA = Path(__file__).parent / "data"


def hilqual(*args, cwd, timeout=300, env=None):
    """Run ``python -m hilqual.cli ARGS`` in ``cwd``; returns the CompletedProcess."""
    full_env = {**os.environ, "CI": "1", **(env or {})}
    return subprocess.run([sys.executable, "-m", "hilqual.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout, env=full_env)
