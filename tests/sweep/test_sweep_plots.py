"""The sweep's plots: the same files drawn on two processes (and a third for the histograms' SVG)
as in one, from the summary's columns as from the database; a copy that fails is made up for."""

from __future__ import annotations

import json
import os
import shutil
import sqlite3

import matplotlib
import pytest

from hilqual.sweep import plots
from hilqual.sweep.analysis import columns
from hilqual import store


@pytest.fixture
def folders(finished_sweep, tmp_path, monkeypatch):
    """Two copies of the finished sweep's database and summary (SVGs made reproducible: the
    date of SOURCE_DATE_EPOCH, a fixed salt for their ids)."""
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "0")
    copies = []
    for name in ("a", "b"):
        folder = tmp_path / name
        folder.mkdir()
        for file in (store.DB_NAME, "summary.json"):
            shutil.copy(finished_sweep / file, folder / file)
        copies.append(folder)
    with matplotlib.rc_context({"svg.hashsalt": "fixed"}):
        yield copies


def _columns(folder, summary):
    connection = sqlite3.connect(folder / store.DB_NAME)
    try:
        return columns(connection, list(summary["parameters"]))
    finally:
        connection.close()


def _files(folder):
    return {path.name: path.read_bytes() for path in sorted((folder / "plots").iterdir())}


def test_parallel_and_serial_plots_are_the_same_files(folders):
    a, b = folders
    summary = json.loads((a / "summary.json").read_text())
    drawn = plots.plot_summary(a, summary, parallel=True)
    plots.plot_summary(b, summary, parallel=False)
    assert sorted(p.name for p in drawn) == sorted(f"{n}.{e}" for n in plots.PLOT_NAMES
                                                   for e in ("png", "svg"))
    assert _files(a) == _files(b)


def test_the_columns_given_draw_what_the_database_gives(folders):
    a, b = folders
    summary = json.loads((a / "summary.json").read_text())
    data = _columns(a, summary)
    plots.plot_summary(a, summary, parallel=False, data=data)
    plots.plot_summary(b, summary, parallel=False)
    assert _files(a) == _files(b)


def test_a_failed_copy_leaves_the_svg_to_the_process_that_forked_it(folders, monkeypatch):
    a, b = folders
    summary = json.loads((a / "summary.json").read_text())
    data = _columns(a, summary)
    here, atomic_file = os.getpid(), plots.atomic_file

    def failing_in_the_copy(path, mode):
        if os.getpid() != here:
            raise OSError("disk full")
        return atomic_file(path, mode)

    monkeypatch.setattr(plots, "atomic_file", failing_in_the_copy)
    drawn = plots._draw("metrics", summary, data, a / "plots", split=True)
    assert [p.name for p in drawn] == ["metrics.png", "metrics.svg"]
    monkeypatch.setattr(plots, "atomic_file", atomic_file)
    plots._draw("metrics", summary, data, b / "plots")
    assert _files(a) == _files(b)


def test_no_process_to_fork_draws_both_files_here(folders, monkeypatch):
    a, b = folders
    summary = json.loads((a / "summary.json").read_text())
    data = _columns(a, summary)

    def no_fork():
        raise BlockingIOError("Resource temporarily unavailable")

    with monkeypatch.context() as patched:
        patched.setattr(plots.os, "fork", no_fork)
        drawn = plots._draw("metrics", summary, data, a / "plots", split=True)
    assert [p.name for p in drawn] == ["metrics.png", "metrics.svg"]
    plots._draw("metrics", summary, data, b / "plots")
    assert _files(a) == _files(b)
