"""Fixtures of the suite tests: run the ``hilqual`` command line in a subprocess."""

from pathlib import Path

import pytest

from suite_helpers import hilqual

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def run_cli(tmp_path):
    def _run(*args, **kwargs):
        return hilqual(*args, cwd=tmp_path, **kwargs)
    return _run
