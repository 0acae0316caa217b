"""Trace files and trace baselines of the bundled suite: sizes, write times, the comparisons.

Runs ``hilqual run-suite --no-report`` once (Parquet traces) and once with
``--trace-format csv``, approves the first into a temporary folder, then prints as
``name: value`` lines:

- ``traces_parquet_mb``, ``traces_csv_mb``: the run folder's traces (records and quiet re-runs);
- ``approved_traces_mb``: what ``hilqual approve`` keeps (the compared columns, float32);
- ``trace_write_parquet_ms``, ``trace_write_csv_ms``: one record (the longest) written;
- ``trace_compare_all_s``: every trace of the run against its approved trace (the gate's tubes);
- ``trace_signals_compared``: how many signals that was.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _cli(*args) -> None:
    result = subprocess.run([sys.executable, "-m", "hilqual.cli", *map(str, args)],
                            capture_output=True, text=True, env={**os.environ, "CI": "1"})
    if result.returncode not in (0, 1):
        raise SystemExit(f"hilqual {args[0]} failed ({result.returncode}): {result.stderr}")


def _mb(folder: Path, pattern: str) -> float:
    return sum(p.stat().st_size for p in folder.rglob(pattern)) / 1e6


def _best_ms(action, repeats: int = 5) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        action()
        times.append(time.perf_counter() - start)
    return 1e3 * min(times)


def main() -> None:
    from hilqual.baselines.document import trace_regressions
    from hilqual.tracefile import read_trace_file, write_trace_file

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        run, approved = tmp / "run", tmp / "approved"
        common = ("--no-report", "--baseline", "none", "--history", tmp / "h.sqlite",
                  "--no-trace-baseline")
        _cli("run-suite", "--out", run, *common)
        _cli("run-suite", "--out", tmp / "csv", "--trace-format", "csv", *common)
        _cli("approve", run, "--approved", approved, "--history", tmp / "h.sqlite")
        print(f"traces_parquet_mb: {_mb(run / 'traces', '*.parquet'):.2f}")
        print(f"traces_csv_mb: {_mb(tmp / 'csv' / 'traces', '*.csv'):.2f}")
        print(f"approved_traces_mb: {_mb(approved, '*.parquet'):.3f}")
        longest = max(run.glob("traces/*.parquet"), key=lambda p: p.stat().st_size)
        frame = read_trace_file(longest)
        print(f"trace_write_parquet_ms: "
              f"{_best_ms(lambda: write_trace_file(frame, tmp / 'w.parquet')):.1f}")
        print(f"trace_write_csv_ms: {_best_ms(lambda: write_trace_file(frame, tmp / 'w.csv')):.1f}")
        document = json.loads((run / "results.json").read_text())
        folder = approved / document["rig"]["name"]
        start = time.perf_counter()
        entries, _ = trace_regressions(document, run, folder)
        print(f"trace_compare_all_s: {time.perf_counter() - start:.3f}")
        print(f"trace_signals_compared: {sum(len(e) for e in entries.values())}")


if __name__ == "__main__":
    main()
