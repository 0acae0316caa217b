"""The sweep's plots: the same files drawn on two processes as in one, from the summary's
columns as from the database."""

from __future__ import annotations

import json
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
