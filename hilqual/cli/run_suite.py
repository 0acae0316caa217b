"""``hilqual run-suite``: every experiment of the catalogue, verdicts, results, the gate.

Exit codes (DESIGN §9): 0 every required verdict passes and nothing regressed; 1 a required
verdict fails (or errs) or a metric regressed against the baseline; 2 usage or input error.
Required = figures of kind ``requirement`` (all fidelity figures too with ``--strict``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hilqual.paths import DEFAULT_CATALOGUE

__all__ = ["add_arguments", "run", "add_common", "options_from", "report_and_summarise"]


def add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, help="run folder (default reports/<run_id>/)")
    parser.add_argument("--seeds", default=None, metavar="N|LIST",
                        help="run every experiment at each seed: a count (3 = seeds 0, 1, 2; "
                             "the default) or a list (0,5,7); each is added to the "
                             "experiment's own seed")
    parser.add_argument("--seed", type=int, default=None,
                        help="one seed only (the same as --seeds N,)")
    parser.add_argument("--rig", help="another rig file (path or name in reference_data/rigs)")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help="override a rig value (amplifier.torque_limit='9.75 N*m') or an "
                             "experiment value by its dotted key (environment.mass='1000 lb')")
    parser.add_argument("--catalogue", type=Path, default=DEFAULT_CATALOGUE,
                        help="catalogue folder (default: the bundled experiments/)")
    parser.add_argument("--figures", type=Path, default=None,
                        help="reference figures file (default reference_data/thesis/figures.toml)")
    parser.add_argument("--history", type=Path, default=Path("reports") / "history.sqlite",
                        help="history database (default reports/history.sqlite)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser)
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--scheduler", default=None, metavar="URL",
                        help="run on a Dask cluster (tcp://host:port; or $HILQUAL_DASK_SCHEDULER)")
    parser.add_argument("-k", dest="pattern", help="only experiments whose id contains or "
                        "glob-matches PATTERN")
    parser.add_argument("--baseline", help="results.json to compare with, or 'none' "
                        "(default: the last accepted full run in the history with the same "
                        "catalogue, rig file and seeds)")
    parser.add_argument("--strict", action="store_true",
                        help="fidelity verdicts are required too")
    parser.add_argument("--no-report", action="store_true", help="skip report.html/report.pdf")


def options_from(args, **extra):
    """The session options of the parsed arguments (``extra``: run-suite's own)."""
    from hilqual.suite.session import SessionOptions, parse_seeds, parse_set_pairs

    if getattr(args, "jobs", 1) < 1:
        from hilqual.errors import InputError

        raise InputError(f"--jobs must be at least 1, got {args.jobs}", key="--jobs")
    return SessionOptions(catalogue=args.catalogue, out=args.out,
                          seeds=parse_seeds(args.seeds, args.seed), rig=args.rig,
                          sets=parse_set_pairs(args.sets), history=args.history,
                          figures=args.figures, **extra)


def _build_reports(run_dir: Path) -> None:
    try:
        from hilqual.report import build_reports
    except (ImportError, AttributeError):
        print("note: report rendering not available yet (hilqual.report.build_reports); "
              "results.json and junit.xml are written")
        return
    try:
        build_reports(run_dir)
    except Exception as exc:  # noqa: BLE001 - a report failure never changes the exit code
        print(f"note: report rendering failed: {type(exc).__name__}: {exc}")


def report_and_summarise(options, no_report: bool) -> int:
    """Run the session, print the summary, render the reports; the gate's exit code."""
    from hilqual.qualify.figures import load_figures
    from hilqual.suite.display import Progress, print_summary
    from hilqual.suite.session import environment_is_ci, run_session

    plain = environment_is_ci()
    with Progress(plain) as progress:
        result = run_session(options, progress)
    figures = load_figures(options.figures) if options.figures else load_figures()
    print_summary(result.outcomes, figures, plain=plain, document=result.document,
                  regressions=result.regressions, failures=result.failures,
                  exit_code=result.exit_code, run_dir=result.run_dir, baseline=result.baseline)
    if not no_report:
        _build_reports(result.run_dir)
    return result.exit_code


def run(args) -> int:
    options = options_from(args, jobs=args.jobs, scheduler=args.scheduler, pattern=args.pattern,
                           baseline=args.baseline, strict=args.strict)
    return report_and_summarise(options, args.no_report)
