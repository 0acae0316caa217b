"""Fixtures of the report tests: synthetic schema 2 run folders (demo_run) rendered once."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # chromium_cdp, demo_run, report_helpers

from demo_run import write_demo_run  # noqa: E402

from hilqual.report import build_reports  # noqa: E402


@pytest.fixture(scope="session")
def rendered_run(tmp_path_factory):
    """A failing-gate run folder with report.html and report.pdf written (shared, read only)."""
    run_dir = write_demo_run(tmp_path_factory.mktemp("demo") / "run")
    build_reports(run_dir)
    return run_dir


@pytest.fixture(scope="session")
def hostile_run(tmp_path_factory):
    """A run whose user text holds HTML and script (demo_run.HOSTILE), both files written."""
    run_dir = write_demo_run(tmp_path_factory.mktemp("hostile") / "run", hostile=True)
    build_reports(run_dir)
    return run_dir


@pytest.fixture(scope="session")
def minimal_run(tmp_path_factory):
    """A run without the optional keys of results.json schema 2 (report.html only)."""
    run_dir = write_demo_run(tmp_path_factory.mktemp("minimal") / "run", minimal=True)
    build_reports(run_dir, pdf=False)
    return run_dir
