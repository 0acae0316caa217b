"""A six-parameter identification, timed as a user waits for it.

Prints ``name: value`` lines:

- ``identify_wall_s``: ``hilqual identify experiments/identify/pressure-loop.toml --jobs 2``
  (six declared rig values, the two pressure chirps P4 and Z1 at three seeds, CMA-ES with a
  budget of 270 evaluations, then 13 evaluations for the identifiability, the identified rig
  file, and the suite's verdicts of the rig before and after on every training and held-out
  experiment at three seeds) -- the whole command in a fresh folder, start-up included.
  Goal on the 2-core machine: ≤ 900 s.
- ``identify_evaluations``: evaluations computed (none reused: a fresh folder);
- ``identify_evaluations_per_s``: of the whole command;
- ``identify_resume_wall_s``: the same command again on the finished folder (every evaluation
  read from the store; the verdict runs and the outputs redone).

The calibrated tables and the compiled code come from the disk cache (a first run fills it).
``--budget N`` runs a smaller search for a quick look (the names then say so).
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
SPEC = ROOT / "experiments" / "identify" / "pressure-loop.toml"


def _identify(spec: Path, out: Path) -> tuple[float, dict]:
    start = time.perf_counter()
    result = subprocess.run([sys.executable, "-m", "hilqual.cli", "identify", str(spec),
                             "--jobs", "2", "--out", str(out)], capture_output=True, text=True,
                            cwd=ROOT)
    wall = time.perf_counter() - start
    if result.returncode != 0:
        raise SystemExit(f"identify failed ({result.returncode}): {result.stderr[-2000:]}")
    return wall, json.loads((out / "summary.json").read_text(encoding="utf-8"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=None, help="a smaller search")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        spec = SPEC
        suffix = ""
        if args.budget is not None:
            spec = Path(tmp) / SPEC.name
            text = SPEC.read_text(encoding="utf-8")
            spec.write_text(text.replace("budget = 270", f"budget = {args.budget}"), encoding="utf-8")
            suffix = f"_budget_{args.budget}"
        out = Path(tmp) / "out"
        wall, summary = _identify(spec, out)
        computed = summary["search"]["computed"]
        print(f"identify_wall_s{suffix}: {wall:.1f}")
        print(f"identify_evaluations{suffix}: {computed}")
        print(f"identify_evaluations_per_s{suffix}: {computed / wall:.2f}")
        resumed, again = _identify(spec, out)
        assert again["search"]["computed"] == 0, "a finished folder must not recompute"
        print(f"identify_resume_wall_s{suffix}: {resumed:.1f}")


if __name__ == "__main__":
    main()
