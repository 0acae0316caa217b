"""Speed of the reports: report.html + report.pdf of a full run folder (goal: <= 4 s).

Prints ``name: value`` lines::

    python benchmarks/bench_report.py              # runs the suite first (--no-report)
    python benchmarks/bench_report.py RUN_DIR      # re-renders an existing run folder
    python benchmarks/bench_report.py --synthetic  # the tests' synthetic schema 2 run, at the
                                                   # catalogue's size (no simulation)

``report_wall_s`` is the wall time of ``hilqual report RUN_DIR`` as a user runs it on a run
the suite has rendered (a new process: imports, reading results.json and the
frequency-response files, hashing the traces -- read only where a plot is drawn -- the plots
read back from the plot cache, the PDF's two halves laid out by WeasyPrint in two processes
started before the run is read, report.html written meanwhile), best of ``--repeat`` runs; ``report_cold_wall_s`` the same with ``--no-cache``
(every plot drawn: the first half's by a worker process while this one lays the first half
out, the second half's pixels and SVGs by the process that lays the second half out).  The
suite run itself is not timed.  ``report_cpu_s`` / ``report_cold_cpu_s`` are the CPU time of that
process and its children (on a machine shared with other work, the wall time moves with the
load; the CPU time less).

To compare two versions of hilqual, render the *same* run folder with each (``RUN_DIR``,
alternating the runs): without it the default mode also compares what each version's suite
writes -- more seeds, more health problems, new sections make a longer report, not a slower
renderer.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TESTS_REPORT = Path(__file__).resolve().parents[1] / "tests" / "report"


def _run_suite(folder: Path) -> Path:
    run_dir = folder / "run"
    done = subprocess.run([sys.executable, "-m", "hilqual.cli", "run-suite", "--no-report",
                           "--jobs", "2", "--baseline", "none", "--out", str(run_dir),
                           "--history", str(folder / "history.sqlite")],
                          capture_output=True, text=True)
    if not (run_dir / "results.json").is_file():
        sys.exit(f"run-suite wrote no results.json (exit {done.returncode}):\n{done.stderr}")
    return run_dir


def _synthetic(folder: Path) -> Path:
    sys.path.insert(0, str(TESTS_REPORT))
    from demo_run import write_demo_run

    return write_demo_run(folder / "run", scale="full")


def _render(run_dir: Path, *extra: str) -> tuple[float, float]:
    """(wall [s], CPU of the child processes [s]) of one ``hilqual report RUN_DIR``."""
    before = os.times()
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "hilqual.cli", "report", str(run_dir), *extra],
                   check=True, capture_output=True)
    wall = time.perf_counter() - start
    after = os.times()
    cpu = (after.children_user - before.children_user
           + after.children_system - before.children_system)
    return wall, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", nargs="?", type=Path, help="an existing run folder")
    parser.add_argument("--synthetic", action="store_true",
                        help="render the tests' synthetic full-size run folder")
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-report-") as tmp:
        if args.run_dir:
            run_dir = args.run_dir
        else:
            run_dir = _synthetic(Path(tmp)) if args.synthetic else _run_suite(Path(tmp))
        cold = [_render(run_dir, "--no-cache") for _ in range(args.repeat)]
        warm = [_render(run_dir) for _ in range(args.repeat)]   # the first fills the cache
        results = json.loads((run_dir / "results.json").read_text())
        traces = sum(p.stat().st_size for p in (run_dir / "traces").glob("*")) / 1e6
        print(f"report_wall_s: {min(w for w, _ in warm):.2f}")
        print(f"report_cpu_s: {min(c for _, c in warm):.2f}")
        print(f"report_cold_wall_s: {min(w for w, _ in cold):.2f}")
        print(f"report_cold_cpu_s: {min(c for _, c in cold):.2f}")
        print(f"report_schema: {results.get('schema')}")
        print(f"report_experiments: {len(results['experiments'])}")
        print(f"report_traces_mb: {traces:.1f}")
        print(f"report_html_mb: {(run_dir / 'report.html').stat().st_size / 1e6:.2f}")
        print(f"report_pdf_mb: {(run_dir / 'report.pdf').stat().st_size / 1e6:.2f}")
        try:  # poppler-utils; without it no page count is printed
            info = subprocess.run(["pdfinfo", str(run_dir / "report.pdf")],
                                  capture_output=True, text=True).stdout
        except FileNotFoundError:
            info = ""
        for line in info.splitlines():
            if line.startswith("Pages:"):
                print(f"report_pdf_pages: {line.split()[1]}")


if __name__ == "__main__":
    main()
