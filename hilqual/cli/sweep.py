"""``hilqual sweep SPEC``: a sweep or Monte Carlo qualification of one experiment.

Exit codes: 0 the sweep ran (its verdict probabilities are findings, not a gate); 2 usage or
input error — bad spec (impossible bounds, unknown parameter, zero samples), unknown
experiment, unreachable Dask scheduler — with a message naming the file, the key and the
problem, and nothing written.  Interrupted (Ctrl-C): 130, finished samples kept; run the
same command again to resume.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from hilqual.cli.options import add_executor_arguments

    parser.epilog = ("exit codes: 0 the sweep ran, whatever its pass probabilities (they are "
                     "findings, not a gate: a requirement passing with probability 0 still "
                     "exits 0, and the summary says so; run-suite is the gate); 2 usage or input "
                     "error, nothing written; 130 interrupted (run again to resume)")
    parser.add_argument("spec", type=Path, help="sweep spec TOML (experiments/sweeps/*.toml)")
    parser.add_argument("--out", type=Path, default=None,
                        help="sweep folder (default reports/sweeps/<spec name>/); an existing "
                             "folder of the same sweep is resumed")
    add_executor_arguments(parser)
    parser.add_argument("--samples", type=int, default=None,
                        help="Monte Carlo samples (per grid point), overrides the spec's")
    parser.add_argument("--seed", type=int, default=None,
                        help="added to the spec's seed and the experiment's own seed, as in "
                             "run and run-suite (0 = the files' own numbers)")
    parser.add_argument("--keep-traces", action="store_true",
                        help="write each sample's trace to <out>/traces/ (CSV)")
    parser.add_argument("--figures", default=None,
                        help="reference figures file (default reference_data/thesis/figures.toml)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG/SVG plots")
    from hilqual.cli.run_suite import add_verbosity

    add_verbosity(parser, quiet="no progress; only the headline and where the results are",
                  verbose="a line per finished sample, also when not on a terminal")


def _print_summary(run, quiet: bool = False) -> None:
    s = run.summary
    print(f"sweep {s['experiment']}: {s['samples']['done']}/{run.total} samples "
          f"({run.computed} computed, {run.skipped} already done, {run.errors} errors) "
          f"in {run.wall_s:.1f} s on {run.executor}")
    if quiet:
        print(f"  results: {run.out}/summary.json, {run.out}/sweep.html")
        return
    for c in s["criteria"]:
        p, (low, high) = c["probability"], c["ci"]
        text = "n/a" if p is None else f"{p:.3f} [{low:.3f}, {high:.3f}]"
        print(f"  P(pass) {c['name']:<40} {c['kind']:<11} {text}")
    never = [c["name"] for c in s["criteria"]
             if c["kind"] == "requirement" and c["probability"] is not None
             and c["probability"] < 1.0]
    if never:
        print(f"  not a gate: exit 0 although {', '.join(never)} (requirement) may fail "
              "(P(pass) < 1 above): a sweep's probabilities are findings; run-suite gates")
    for metric, ranking in s["sensitivity"].items():
        top = [r for r in ranking if r["spearman_rho"] is not None][:3]
        if top:
            print(f"  sensitivity {metric}: " +
                  ", ".join(f"{r['parameter']} {r['spearman_rho']:+.2f}" for r in top))
    plots = f", {run.out}/plots/" if (run.out / "plots").is_dir() else ""
    print(f"  results: {run.out}/summary.json, {run.out}/samples.sqlite{plots}, "
          f"{run.out}/sweep.html")


def run(args) -> int:
    from hilqual.cli.options import check_executor_arguments
    from hilqual.cli.progress import Progress
    from hilqual.cli.run_suite import verbosity_of
    from hilqual.limits import MAX_SWEEP_SAMPLES, check_count, check_seed
    from hilqual.errors import InputError
    from hilqual.interrupts import terminate_as_interrupt
    from hilqual.sweep.collector import frozen_objects
    from hilqual.sweep.runner import run_sweep
    from hilqual.sweep.spec import load_sweep_spec

    if args.samples is not None and args.samples < 1:
        raise InputError(f"--samples must be at least 1, got {args.samples} (zero samples: "
                         "nothing to sweep)", key="--samples")
    if args.samples is not None:
        check_count(args.samples, "--samples", high=MAX_SWEEP_SAMPLES,
                    what="samples per grid point")
    if args.seed is not None:
        check_seed(args.seed, "--seed")
    check_executor_arguments(args)
    spec = load_sweep_spec(args.spec, samples=args.samples, seed=args.seed)
    progress = Progress("sweep", lambda done, total: f"{done}/{total} samples",
                        verbosity_of(args), finished=lambda done, total: done == total)
    with terminate_as_interrupt(), frozen_objects():  # what is imported and built so far
        result = run_sweep(spec, args.out, jobs=args.jobs, scheduler=args.scheduler,
                           keep_traces=args.keep_traces, figures_path=args.figures,
                           plots=not args.no_plots, progress=progress)
    progress.end()
    _print_summary(result, quiet=args.quiet)
    sys.stdout.flush()
    return 0
