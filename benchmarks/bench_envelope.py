"""The envelope map's wall time: ``hilqual envelope experiments/envelope/cylinder-envelope.toml
--jobs 2`` as a user waits for it (start-up, every point on both rigs at three seeds, the
ideal-actuator comparisons, summary.json and envelope.html).

Prints ``name: value`` lines:

- ``envelope_wall_s``: the whole command; goal on the 2-core machine: <= 600 s;
- ``envelope_runs``: simulations in it (points x rigs x seeds);
- ``envelope_runs_per_s``.

``--jobs N`` changes the pool.  The compiled code and the motor rig's calibrated tables come
from the disk cache (a first run fills it).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "experiments" / "envelope" / "cylinder-envelope.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "hilqual.cli", "envelope", str(SPEC), "--jobs",
                        str(args.jobs), "--out", out], check=True, capture_output=True)
        wall = time.perf_counter() - start
        runs = json.loads((Path(out) / "summary.json").read_text())["runs"]
    print(f"envelope_wall_s: {wall:.1f}")
    print(f"envelope_runs: {runs}")
    print(f"envelope_runs_per_s: {runs / wall:.2f}")


if __name__ == "__main__":
    main()
