"""Are two runs' results the same?  Every metric at every seed and sweep point, and every verdict.

A change meant to keep the results (a refactor, a faster path) is checked by running the suite
before and after it on the same seeds and comparing the two run folders::

    python -m hilqual.suite.same RUN_BEFORE RUN_AFTER

It prints each difference (``<experiment> | <point> | <seed> | <metric>: before -> after``,
values as floats at full precision; a verdict as ``pass fail pass`` over the seeds) and exits
0 when there is none, 1 when there is, 2 on a folder that is not a schema-2 run.  Unlike
``hilqual approve --check`` (regression rules, 6 significant digits) nothing is tolerated:
a last-bit change of one metric is a difference.  NaN and a metric not computed (null) equal
themselves.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from hilqual.errors import InputError
from hilqual.suite.approve import metric_values, read_run, verdict_keys

__all__ = ["metric_values", "differences", "main"]


def _same(a: float | None, b: float | None) -> bool:
    if a is None or b is None:
        return a is b
    return a == b or (math.isnan(a) and math.isnan(b))


def differences(before: dict, after: dict) -> list[str]:
    """Every metric value and verdict of ``after`` that is not that of ``before``."""
    out = []
    if before["seeds"] != after["seeds"]:
        return [f"the runs have other seeds: {before['seeds']} and {after['seeds']}"]
    for what, old, new in (("metric", metric_values(before), metric_values(after)),
                           ("verdict", verdict_keys(before), verdict_keys(after))):
        for key in sorted(set(old) | set(new)):
            if key not in old or key not in new:
                out.append(f"{what} only in the {'second' if key in new else 'first'} run: {key}")
            elif not (_same(old[key], new[key]) if what == "metric" else old[key] == new[key]):
                out.append(f"{what} {key}: {old[key]!r} -> {new[key]!r}")
    return out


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
    found = differences(before, after)
    for line in found:
        print(line)
    count = len(metric_values(after))
    print(f"{len(found)} difference(s); {count} metric values and "
          f"{len(verdict_keys(after))} verdicts compared")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
