"""``hilqual run`` starts the report's PDF processes before the run and stops them after,
whatever happens; with ``--no-report`` it starts none."""

import argparse

import pytest

import hilqual.report
from hilqual.cli import run as run_command


class _Process:
    def __init__(self, log):
        self.log = log
        log.append("started")

    def close(self):
        self.log.append("closed")


def _args(no_report: bool):
    parser = argparse.ArgumentParser()
    run_command.add_arguments(parser)
    return parser.parse_args(["S1-speed-chirp", *(["--no-report"] if no_report else [])])


@pytest.mark.parametrize("fails", [False, True])
def test_the_processes_are_given_to_the_report_and_stopped_after(monkeypatch, fails):
    log, given = [], []
    monkeypatch.setattr(hilqual.report, "pdf_processes", lambda: [_Process(log), _Process(log)])
    monkeypatch.setattr(run_command, "options_from", lambda args, **extra: "options")

    def report_and_summarise(options, no_report, verbosity, processes):
        given.append(processes)
        assert log == ["started", "started"]   # before the run
        if fails:
            raise KeyboardInterrupt
        return 0

    monkeypatch.setattr(run_command, "report_and_summarise", report_and_summarise)
    if fails:
        with pytest.raises(KeyboardInterrupt):
            run_command.run(_args(no_report=False))
    else:
        assert run_command.run(_args(no_report=False)) == 0
    assert len(given[0]) == 2 and log == ["started", "started", "closed", "closed"]


def test_no_report_starts_no_process(monkeypatch):
    monkeypatch.setattr(hilqual.report, "pdf_processes", lambda: pytest.fail("started"))
    monkeypatch.setattr(run_command, "options_from", lambda args, **extra: "options")
    monkeypatch.setattr(run_command, "report_and_summarise",
                        lambda options, no_report, verbosity, processes: processes is None)
    assert run_command.run(_args(no_report=True)) is True
