"""Wall time of the everyday commands, each a fresh process as a user starts it.

Prints ``name: value`` lines (seconds, the best of several runs)::

    python benchmarks/bench_cli.py [--runs N] [--no-run]

``help_wall_s`` is ``hilqual --help`` (goal <= 0.5 s: the commands import what they need only
when they run); ``version_wall_s`` is ``hilqual --version``; ``run_suite_help_wall_s`` is
``hilqual run-suite --help`` (its module and argparse only); ``list_wall_s`` is ``hilqual
list`` (goal <= 0.5 s: the catalogue's index, nothing compiled or calibrated);
``history_wall_s`` is ``hilqual history`` on a history of one S3 run; ``run_s1_wall_s`` is
``hilqual run S1-speed-chirp`` (three seeds, results.json, junit.xml, report.html and
report.pdf) with warm caches (goal <= 3 s), ``run_s1_no_report_wall_s`` the same with
``--no-report``; ``python_startup_wall_s`` is a bare ``python -c pass``, what no command can go
below.  The runs write into a temporary folder; the compiled engine, calibration and plot
caches are those of the user (warmed by a first run that is not counted).  Python's own cache
of compiled modules (``__pycache__``) is one of them: the commands run with it even where
``PYTHONDONTWRITEBYTECODE`` is set in the calling shell, as an installed hilqual has its
``.pyc`` files (without them every process compiles each module it imports, about a second of
CPU for a run); ``--no-bytecode`` times them as that shell would.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

LIMIT_HELP_S = 0.5
#: the environment of the timed commands (``main`` drops PYTHONDONTWRITEBYTECODE from it)
ENV = dict(os.environ)


def _wall(argv: list[str], runs: int) -> float:
    subprocess.run(argv, check=True, capture_output=True, env=ENV)  # warm, not counted
    best = float("inf")
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run(argv, check=True, capture_output=True, env=ENV)
        best = min(best, time.perf_counter() - start)
    return best


def _run_lines(cli: list[str], runs: int, folder: Path) -> dict[str, float]:
    history = str(folder / "history.sqlite")
    subprocess.run([*cli, "run-suite", "-k", "S3-speed-step", "--seed", "0", "--no-report",
                    "--out", str(folder / "s3"), "--history", history], capture_output=True,
                   env=ENV)
    run = [*cli, "run", "S1-speed-chirp", "--out", str(folder / "s1")]
    return {"history_wall_s": _wall([*cli, "history", "--history", history], runs),
            "run_s1_wall_s": _wall(run, max(1, runs // 2)),
            "run_s1_no_report_wall_s": _wall([*run, "--no-report"], max(1, runs // 2))}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=7, help="runs per line (best is printed)")
    parser.add_argument("--no-run", action="store_true", help="skip history and run S1")
    parser.add_argument("--no-bytecode", action="store_true",
                        help="keep PYTHONDONTWRITEBYTECODE of the calling shell")
    args = parser.parse_args()
    if not args.no_bytecode:
        ENV.pop("PYTHONDONTWRITEBYTECODE", None)
    runs = args.runs
    cli = [sys.executable, "-m", "hilqual.cli"]
    lines = {
        "python_startup_wall_s": _wall([sys.executable, "-c", "pass"], runs),
        "help_wall_s": _wall([*cli, "--help"], runs),
        "version_wall_s": _wall([*cli, "--version"], runs),
        "run_suite_help_wall_s": _wall([*cli, "run-suite", "--help"], runs),
        "list_wall_s": _wall([*cli, "list"], runs),
    }
    if not args.no_run:
        with tempfile.TemporaryDirectory(prefix="bench-cli-") as tmp:
            lines.update(_run_lines(cli, runs, Path(tmp)))
    for name, value in lines.items():
        print(f"{name}: {value:.3f}")
    print(f"bytecode_cache: {int('PYTHONDONTWRITEBYTECODE' not in ENV)}")
    print(f"help_within_limit: {int(lines['help_wall_s'] <= LIMIT_HELP_S)}")
    print(f"list_within_limit: {int(lines['list_wall_s'] <= LIMIT_HELP_S)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
