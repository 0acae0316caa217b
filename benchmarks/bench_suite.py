"""Wall time of the whole bundled suite: ``hilqual run-suite --jobs 2 --no-report``.

Prints ``suite_wall_s: <value>`` (and the single-process time for comparison) as
``name: value`` lines.  Goal on the 2-core machine: ≤ 20 s with --jobs 2.
The rig's calibrated tables and the compiled code come from the disk cache (a warm-up run
fills it first, so the figure is the suite, not the one-off calibration).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _run(jobs: int, out: Path) -> float:
    cmd = [sys.executable, "-m", "hilqual.cli", "run-suite", "--jobs", str(jobs), "--no-report",
           "--baseline", "none", "--out", str(out), "--history", str(out.parent / "h.sqlite")]
    start = time.perf_counter()
    result = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "CI": "1"})
    wall = time.perf_counter() - start
    if result.returncode not in (0, 1):
        raise SystemExit(f"run-suite failed ({result.returncode}): {result.stderr}")
    return wall


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _run(2, tmp / "warm")
        print(f"suite_wall_s: {_run(2, tmp / 'jobs2'):.2f}")
        print(f"suite_wall_jobs1_s: {_run(1, tmp / 'jobs1'):.2f}")


if __name__ == "__main__":
    main()
