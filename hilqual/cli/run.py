"""``hilqual run ID [ID ...]``: run chosen experiments, write their results (no gate history).

The verdicts, results.json and junit.xml are those of ``run-suite``; the run is not added to
the history (a partial run is no baseline) and no regression check is made (of the metrics or
of the traces against the approved run's).  A few experiments run on one core: the report's
PDF processes are started first and import WeasyPrint on the other while they run
(:func:`hilqual.report.pdf_processes`).
"""

from __future__ import annotations

from contextlib import contextmanager

from hilqual.cli.run_suite import add_common, options_from, report_and_summarise, verbosity_of

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    parser.add_argument("ids", nargs="+", metavar="ID", help="experiment ids (hilqual list)")
    add_common(parser)
    parser.add_argument("--no-report", action="store_true", help="skip report rendering")


def run(args) -> int:
    with _pdf_processes(not args.no_report) as processes:
        options = options_from(args, ids=tuple(args.ids), baseline="none", record=False,
                               trace_baseline=None)
        return report_and_summarise(options, args.no_report, verbosity_of(args), processes)


@contextmanager
def _pdf_processes(wanted: bool):
    """The report's PDF processes (None without a report), stopped at the end."""
    if not wanted:
        yield None
        return
    from hilqual.report import pdf_processes

    processes = pdf_processes()
    try:
        yield processes
    finally:
        for process in reversed(processes):
            process.close()
