"""Are two runs' results the same?  Every metric at every seed and sweep point, and every verdict.

A change meant to keep the results (a refactor, a faster path) is checked by running the suite
before and after it on the same seeds and comparing the two run folders::

    python -m hilqual.suite.same RUN_BEFORE RUN_AFTER

It prints each difference (``<experiment> | <point> | <seed> | <metric>: before -> after``,
values as floats at full precision; a verdict as ``pass fail pass`` over the seeds) and exits
0 when there is none, 1 when there is, 2 on a folder that is not a run (results.json of
schema 3, or 2: the two schemas compare alike).  Unlike
``hilqual approve --check`` (regression rules, 6 significant digits) nothing is tolerated:
a last-bit change of one metric is a difference.  NaN and a metric not computed (null) equal
themselves.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from hilqual.errors import InputError
from hilqual.results import Results
from hilqual.suite.approve import metric_values, read_run, verdict_keys

__all__ = ["differences", "main"]


def _keyed(results: Results) -> tuple[dict, dict]:
    """(metric values, verdicts) of a run by their keys."""
    return metric_values(results), verdict_keys(results)


def _same(a, b) -> bool:
    """Equal values; NaN equals NaN (None, not computed, equals only itself)."""
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def _compare(seeds: tuple, before: tuple[dict, dict], after: tuple[dict, dict]) -> list[str]:
    if seeds[0] != seeds[1]:
        return [f"the runs have other seeds: {seeds[0]} and {seeds[1]}"]
    out = []
    for what, old, new in zip(("metric", "verdict"), before, after):
        for key in sorted(set(old) | set(new)):
            if key not in old or key not in new:
                out.append(f"{what} only in the {'second' if key in new else 'first'} run: {key}")
            elif not _same(old[key], new[key]):
                out.append(f"{what} {key}: {old[key]!r} -> {new[key]!r}")
    return out


def differences(before: Results, after: Results) -> list[str]:
    """Every metric value and verdict of ``after`` that is not that of ``before``."""
    return _compare((before.seeds, after.seeds), _keyed(before), _keyed(after))


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: python -m hilqual.suite.same RUN_BEFORE RUN_AFTER", file=sys.stderr)
        return 2
    try:
        before, after = (read_run(Path(a)) for a in args)
    except InputError as exc:
        print(f"hilqual: error: {exc}", file=sys.stderr)
        return 2
    metrics, verdicts = keyed = _keyed(after)
    found = _compare((before.seeds, after.seeds), _keyed(before), keyed)
    for line in found:
        print(line)
    print(f"{len(found)} difference(s); {len(metrics)} metric values and {len(verdicts)} "
          "verdicts compared")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
