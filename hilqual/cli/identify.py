"""``hilqual identify``: calibrate a twin's declared uncertain parameters on some figures.

    hilqual identify SPEC [--jobs N] [--scheduler URL] [--out DIR]
    hilqual identify --figures-from RESULTS.json --figures-out FILE [--tolerance 0.02]

The first form runs (or resumes) the identification of ``SPEC`` (``experiments/identify/``)
and writes ``reports/identify-<id>/``; the second turns the results.json of a run -- e.g.
``hilqual run-suite --rig traces:DIR`` on recordings of a real rig -- into a figures file of
measured bands that a spec can name (:mod:`hilqual.identify.measured`).

Exit codes: 0 the identification ran (its verdicts are findings, not a gate); 2 usage or input
error (unknown parameter, bounds outside the declared range, a held-out figure also in
training, zero budget, unreachable scheduler ...), naming the file and the key, nothing
written; 130 interrupted (finished evaluations kept: run the same command again to resume).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hilqual.errors import InputError

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from hilqual.cli.options import add_executor_arguments
    from hilqual.cli.run_suite import add_verbosity

    parser.add_argument("spec", type=Path, nargs="?", default=None,
                        help="identification spec TOML (experiments/identify/*.toml)")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default reports/identify-<spec name>/); a folder "
                             "of the same identification is resumed")
    add_executor_arguments(parser)
    add_verbosity(parser, quiet="no progress on stderr (the summary is still printed)",
                  verbose="a progress line per evaluation also when stderr is not a terminal")
    parser.add_argument("--figures-from", type=Path, default=None, metavar="RESULTS",
                        help="make a figures file from a results.json instead (measured bands)")
    parser.add_argument("--figures-out", type=Path, default=None, metavar="FILE",
                        help="the figures file --figures-from writes")
    parser.add_argument("--tolerance", type=float, default=0.02,
                        help="relative half-width of each measured band (default 0.02 = ±2 %%)")


def _print(run) -> None:
    s = run.summary
    print(f"identify {s['id']}: {s['search']['evaluations']} evaluations "
          f"({run.computed} computed, {run.reused} reused) in {run.wall_s:.1f} s on {run.executor}; "
          f"stopped: {s['search']['stop']}")
    print(f"  training objective [band widths]: prior {s['objective']['prior']:.4g} -> "
          f"identified {s['objective']['best']:.4g}")
    for p in s["parameters"]:
        flag = "determined" if p["determined"] else "NOT determined by the training figures"
        flag += ", at a bound of its range" if p["at_bound"] else ""
        print(f"  {p['key']:<44} {p['prior']:.4g} -> {p['identified']:.6g} {p['unit']} "
              f"(s.e. {p['standard_error_z']:.3g} of its range: {flag})")
    for role in ("training", "held_out"):
        rate, bands = s["verdicts"]["pass_rate"][role], s["verdicts"]["band_pass_rate"][role]
        before, after = rate["before"], rate["after"]
        if before["total"]:
            print(f"  {role} criteria passing at seeds {s['verdicts']['seeds']}: "
                  f"before {before['pass']}/{before['total']}, after {after['pass']}/{after['total']}"
                  f" (bands met with health set aside: before {bands['before']['pass']}, "
                  f"after {bands['after']['pass']})")
    print(f"  results: {run.out}/summary.json, {run.out}/identify.html, {s['files']['rig']}")
    print(f"  run the suite on it: {s['commands']['suite']}")


def run(args) -> int:
    if args.figures_from is not None:
        from hilqual.identify.measured import figures_from_results

        if args.spec is not None:
            raise InputError("give a SPEC or --figures-from, not both", key="--figures-from")
        if args.figures_out is None:
            raise InputError("--figures-from needs --figures-out FILE", key="--figures-out")
        path = figures_from_results(args.figures_from, args.figures_out, tolerance=args.tolerance)
        print(f"figures of {args.figures_from} written to {path} (±{args.tolerance:g} relative)")
        return 0
    if args.spec is None:
        raise InputError("give an identification SPEC (or --figures-from RESULTS.json)", key="SPEC")
    from hilqual.cli.options import check_executor_arguments
    import time

    from hilqual.cli.progress import Progress, evaluations_text
    from hilqual.cli.run_suite import verbosity_of
    from hilqual.identify.runner import run_identification
    from hilqual.interrupts import terminate_as_interrupt
    from hilqual.identify.spec import load_identify_spec

    check_executor_arguments(args)
    spec = load_identify_spec(args.spec)
    progress = Progress("identify", evaluations_text(spec.budget, time.monotonic()),
                        verbosity_of(args))
    with terminate_as_interrupt():
        result = run_identification(spec, args.out, jobs=args.jobs, scheduler=args.scheduler,
                                    progress=progress)
    progress.end()
    _print(result)
    sys.stdout.flush()
    return 0
