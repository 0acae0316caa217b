"""Start-up time of the command line (issue "Hardening and everyday use": ``--help`` <= 0.5 s).

Prints ``name: value`` lines (seconds, the best of several runs in fresh interpreters)::

    python benchmarks/bench_cli.py [--runs N]

``help_wall_s`` is ``hilqual --help`` (must stay at or below 0.5 s: the commands import what
they need only when they run); ``version_wall_s`` is ``hilqual --version``;
``run_suite_help_wall_s`` is ``hilqual run-suite --help`` (its module and argparse only);
``python_startup_wall_s`` is a bare ``python -c pass``, what no command can go below.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

LIMIT_HELP_S = 0.5


def _wall(argv: list[str], runs: int) -> float:
    best = float("inf")
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run(argv, check=True, capture_output=True)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=7, help="runs per line (best is printed)")
    runs = parser.parse_args().runs
    cli = [sys.executable, "-m", "hilqual.cli"]
    lines = {
        "python_startup_wall_s": _wall([sys.executable, "-c", "pass"], runs),
        "help_wall_s": _wall([*cli, "--help"], runs),
        "version_wall_s": _wall([*cli, "--version"], runs),
        "run_suite_help_wall_s": _wall([*cli, "run-suite", "--help"], runs),
    }
    for name, value in lines.items():
        print(f"{name}: {value:.3f}")
    print(f"help_within_limit: {int(lines['help_wall_s'] <= LIMIT_HELP_S)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
