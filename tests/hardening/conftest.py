"""Fixtures of the hardening tests: no simulation may be reached, a folder's files, and the
check of one refused input (exit 2, named, nothing written)."""

from pathlib import Path

import pytest


@pytest.fixture
def no_simulation(monkeypatch):
    """Reaching a calibration, a task or an executor fails the test: the error must be found
    before any of them."""
    def forbidden(*args, **kwargs):
        raise AssertionError("simulation reached: the input error was not found first")

    import hilqual.executors
    import hilqual.rig
    import hilqual.suite.runner

    monkeypatch.setattr(hilqual.suite.runner, "prepare_rig", forbidden)
    monkeypatch.setattr(hilqual.suite.runner, "run_tasks", forbidden)
    monkeypatch.setattr(hilqual.rig, "calibrated_tables", forbidden)
    monkeypatch.setattr(hilqual.executors, "make_executor", forbidden)


def _tree(folder: Path) -> dict[str, int]:
    return {str(p.relative_to(folder)): (p.lstat().st_size if not p.is_dir() else -1)
            for p in folder.rglob("*")}


@pytest.fixture
def tree():
    """``tree(folder)``: {relative path: size (-1 for a folder)} of everything in it, links
    not followed: "nothing written" is the same tree before and after."""
    return _tree


@pytest.fixture
def refused(tmp_path, monkeypatch, capsys, no_simulation):
    """``refused(build)``: ``build(work)`` -> (argv, texts) is run in a fresh folder ``work``
    by the command line in-process; it must exit 2 with every text in its error, without a
    traceback and without writing anything."""
    from hilqual.cli import main

    def check(build) -> str:
        work = tmp_path / "work"
        work.mkdir()
        monkeypatch.chdir(work)
        monkeypatch.setenv("CI", "1")
        argv, named = build(work)
        before = _tree(work)
        code = main([str(a) for a in argv])
        err = capsys.readouterr().err
        assert code == 2, err
        for text in named:
            assert text in err, (text, err)
        assert "Traceback" not in err
        assert _tree(work) == before, "something was written"
        return err
    return check
