"""Fixtures of the report tests: synthetic schema 2 run folders (demo_run) rendered once."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # chromium_cdp, demo_run, report_helpers

from demo_run import write_demo_run  # noqa: E402

from hilqual.report import build_reports  # noqa: E402


def _rendered(built_once, name: str, pdf: bool = True, **demo) -> Path:
    def build(folder):
        write_demo_run(folder / "run", **demo)
        build_reports(folder / "run", pdf=pdf)

    return built_once(name, build) / "run"


@pytest.fixture(scope="session")
def rendered_run(built_once):
    """A failing-gate run folder with report.html and report.pdf written (shared, read only)."""
    return _rendered(built_once, "report-demo")


@pytest.fixture(scope="session")
def hostile_run(built_once):
    """A run whose user text holds HTML and script (demo_run.HOSTILE), both files written."""
    return _rendered(built_once, "report-hostile", hostile=True)


@pytest.fixture(scope="session")
def minimal_run(built_once):
    """A run without the optional keys of results.json schema 2 (report.html only)."""
    return _rendered(built_once, "report-minimal", pdf=False, minimal=True)
