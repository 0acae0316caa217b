"""Fixtures of the hardening tests: a folder's files, and the check of one refused input (exit
2, named, nothing written; ``no_simulation`` of tests/conftest.py guards it)."""

from pathlib import Path

import pytest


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
