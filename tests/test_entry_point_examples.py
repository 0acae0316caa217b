"""The Examples of hilqual's entry points run as written (numpydoc, python-control's habit):
a reader who copies one gets what it says."""

from __future__ import annotations

import doctest

import pytest

import hilqual
from hilqual.qualify import measure
from hilqual.rig import twin
from hilqual.suite import runner, session

ENTRY_POINTS = [(twin, "simulate"), (measure, "measure"), (runner, "run_experiment"),
                (session, "run_session")]


@pytest.mark.parametrize("module, name", ENTRY_POINTS, ids=[n for _, n in ENTRY_POINTS])
def test_the_example_runs(module, name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # an example that writes a run folder writes it here
    function = getattr(module, name)
    assert "Examples\n    --------" in function.__doc__, f"{name} has no Examples section"
    finder = doctest.DocTestFinder(recurse=False)
    runner_ = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in finder.find(function, name, globs=dict(vars(module))):  # as --doctest-modules
        result = runner_.run(test)
        assert result.failed == 0 and result.attempted > 0, name


def test_the_package_index_names_the_entry_points():
    """``import hilqual`` is light (nothing compiled or calibrated) and its index reaches each
    entry point."""
    for name in ("simulate", "load_rig", "Scenario", "PortSetup", "load_experiment",
                 "load_catalogue", "run_experiment", "run_session", "SessionOptions", "measure"):
        assert name in hilqual.__all__
        assert callable(getattr(hilqual, name))
