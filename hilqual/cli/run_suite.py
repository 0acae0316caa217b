"""``hilqual run-suite``: every experiment of the catalogue, verdicts, results, the gate.

Exit codes: 0 every required verdict passes and nothing regressed; 1 a required
verdict fails (or errs) or a metric regressed against the baseline; 2 usage or input error.
Required = figures of kind ``requirement`` (all fidelity figures too with ``--strict``).
``--linear`` (here and in ``hilqual run``) adds each experiment's linear analysis to its
results.json entry (``linear_analysis``, docs/RESULTS.md); it changes no verdict.  The traces
are compared with the approved run's (``--approved DIR``, ``--no-trace-baseline``): a signal
that leaves its tolerance tube is a regression (hilqual.baselines).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hilqual.cli.options import check_executor_arguments, say_font_note
from hilqual.paths import DEFAULT_CATALOGUE

__all__ = ["add_arguments", "run", "add_common", "add_verbosity", "verbosity_of",
           "options_from", "report_and_summarise"]


def add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, help="run folder (default reports/<run_id>/)")
    parser.add_argument("--seeds", default=None, metavar="N|LIST",
                        help="run every experiment at each seed: a count (3 = seeds 0, 1, 2; "
                             "the default) or a list (0,5,7); each is added to the "
                             "experiment's own seed")
    parser.add_argument("--seed", type=int, default=None,
                        help="one seed only (the same as --seeds N,): N is added to each "
                             "experiment's own seed, as in sweep (0 = the file's own seed)")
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
    parser.add_argument("--history-wait", type=float, default=None, metavar="SECONDS",
                        help="how long a history locked by another process is waited for "
                             "(default 30); a run that cannot be recorded fails the gate")
    parser.add_argument("--trace-format", choices=("parquet", "csv"), default="parquet",
                        help="the traces' file format: parquet (default: exact float64, "
                             "compressed, units and run identity in its metadata) or csv "
                             "(7 significant digits)")
    parser.add_argument("--linear", action="store_true",
                        help="also each experiment's linear analysis (modes, motor-hose "
                             "damping, margins; twin rigs only; ~3-21 s each) into "
                             "results.json and the report")
    add_verbosity(parser)


def add_verbosity(parser: argparse.ArgumentParser,
                  quiet: str = "print only what fails the gate, the gate and the report paths",
                  verbose: str = "also a line per finished task and each stage's time") -> None:
    """``-q/--quiet`` and ``-v/--verbose`` (hilqual.suite.display: what each prints)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-q", "--quiet", action="store_true", help=quiet)
    group.add_argument("-v", "--verbose", action="store_true", help=verbose)


def verbosity_of(args) -> int:
    """-1 quiet, 0 default, 1 verbose."""
    return -1 if getattr(args, "quiet", False) else 1 if getattr(args, "verbose", False) else 0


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
    parser.add_argument("--approved", type=Path, default=None, metavar="DIR",
                        help="folder of the approved files, whose <rig>/ traces this run's "
                             "are compared with (default reference_data/approved)")
    parser.add_argument("--no-trace-baseline", action="store_true",
                        help="do not compare the traces with the approved run's (tolerance "
                             "tubes; a trace that leaves its tube fails the gate)")


def options_from(args, **extra):
    """The session options of the parsed arguments (``extra``: run-suite's own)."""
    from hilqual.suite.session import SessionOptions, parse_seeds, parse_set_pairs

    from hilqual.errors import InputError

    check_executor_arguments(args)
    wait = args.history_wait
    if wait is not None and not 0 <= wait <= 86400:
        raise InputError(f"--history-wait takes 0 to 86400 seconds, got {wait:g}",
                         key="--history-wait")
    if wait is not None:
        extra["history_wait"] = wait
    return SessionOptions(catalogue=args.catalogue, out=args.out,
                          seeds=parse_seeds(args.seeds, args.seed), rig=args.rig,
                          sets=parse_set_pairs(args.sets), history=args.history,
                          figures=args.figures, linear=getattr(args, "linear", False),
                          trace_format=getattr(args, "trace_format", "parquet"), **extra)


def _build_reports(run_dir: Path, progress, experiments: int,
                   processes: list | None = None) -> list[Path]:
    """report.html and report.pdf (``processes``: the PDF's, started before the run, see
    :func:`hilqual.report.pdf_processes`); a failure is a note, never another exit code."""
    import time

    from hilqual import timings
    from hilqual.report import build_reports

    progress.stage(f"rendering {run_dir / 'report.html'} and report.pdf ("
                   f"{timings.estimate(f'report:{experiments}', 'not rendered here before')})")
    start = time.perf_counter()
    try:
        paths = build_reports(run_dir, stage=lambda text: progress.stage(f"report: {text}"),
                              processes=processes)
    except Exception as exc:  # noqa: BLE001 - a report failure never changes the exit code
        print(f"note: report rendering failed: {type(exc).__name__}: {exc}")
        return []
    timings.record(f"report:{experiments}", time.perf_counter() - start)
    progress.stage(f"reports rendered ({time.perf_counter() - start:.1f} s)")
    say_font_note(progress.stage)
    return paths


def _approved_state(result, verbosity: int):
    """(approved file, differences) of a whole-catalogue run whose rig has approved verdicts,
    read back from its results.json as ``hilqual approve RUN --check`` reads it; else None."""
    from hilqual.errors import InputError
    from hilqual.suite.approve import approved_path, compare_with_approved, read_run

    results = result.results
    if (verbosity < 0 or results.catalogue.partial
            or not approved_path(results.rig.name).is_file()):
        return None
    try:
        path, _, problems = compare_with_approved(read_run(result.run_dir))
    except InputError:
        return None
    return path, problems


def report_and_summarise(options, no_report: bool, verbosity: int = 0,
                         processes: list | None = None) -> int:
    """Run the session, print the summary, render the reports; the gate's exit code
    (``processes``: the PDF's layout processes, started before the run)."""
    from hilqual.qualify.figures import load_figures
    from hilqual.suite.display import Progress, print_summary
    from hilqual.suite.screen import wrap
    from hilqual.suite.session import environment_is_ci, run_session

    plain = environment_is_ci()
    with Progress(plain, verbosity=verbosity) as progress:
        result = run_session(options, progress)
    figures = load_figures(options.figures) if options.figures else load_figures()
    print_summary(result.outcomes, figures, plain=plain, document=result.document,
                  regressions=result.regressions, failures=result.failures,
                  exit_code=result.exit_code, run_dir=result.run_dir, baseline=result.baseline,
                  verbosity=verbosity, approved=_approved_state(result, verbosity))
    written = [result.run_dir / "results.json", result.run_dir / "junit.xml"]
    if not no_report:
        with Progress(plain, verbosity=verbosity) as progress:
            written += _build_reports(result.run_dir, progress, len(result.outcomes),
                                      processes)
    print(wrap("written: " + ", ".join(map(str, written))))
    return result.exit_code


def run(args) -> int:
    from hilqual.paths import APPROVED_DIR

    approved = None if args.no_trace_baseline else (args.approved or APPROVED_DIR)
    options = options_from(args, jobs=args.jobs, scheduler=args.scheduler, pattern=args.pattern,
                           baseline=args.baseline, strict=args.strict, trace_baseline=approved)
    return report_and_summarise(options, args.no_report, verbosity_of(args))
