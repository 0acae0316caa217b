"""No lost runs, no half files: the history under a lock, a signal during the record, a full
disk, links placed where a run writes.

The order of the final writes (hilqual.suite.session): the history row, then junit.xml, then
results.json.  A run that could not be recorded fails the gate and both files say so.
"""

import contextlib
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from suite_helpers import DATA, hilqual

from hilqual.tracefile import read_trace_file

OK = DATA / "ok"
#: the short S3 run of the test catalogue, one seed: ~1 s of simulation once calibrated
S3 = ("run-suite", "--catalogue", OK, "-k", "S3", "--seeds", "1", "--no-report")


def _history_runs(path: Path) -> list[str]:
    db = sqlite3.connect(path)
    try:
        assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        orphans = db.execute("SELECT count(*) FROM metrics WHERE run_id NOT IN "
                             "(SELECT run_id FROM runs)").fetchone()[0]
        assert orphans == 0
        return [r[0] for r in db.execute("SELECT run_id FROM runs ORDER BY rowid")]
    finally:
        db.close()


def _temporaries(folder: Path) -> list[str]:
    return [str(p) for p in folder.rglob("*.tmp")]


@contextlib.contextmanager
def _holding(path: Path, how: str):
    """Another process's connection holding ``BEGIN IMMEDIATE`` (others may read, not write)
    or ``BEGIN EXCLUSIVE`` (others may do neither) on ``path`` for the ``with`` block."""
    lock = sqlite3.connect(path, isolation_level=None)
    lock.execute(f"BEGIN {how}")
    try:
        yield lock
    finally:
        lock.rollback()
        lock.close()


@pytest.fixture
def recorded_once(built_once, tmp_path):
    """A history with one recorded run (and a warm calibration cache), in ``tmp_path`` as a
    run there would have left it (the run made once per session, its folder and history
    copied)."""
    def build(folder):
        result = hilqual(*S3, "--out", folder / "first", cwd=folder)
        assert result.returncode == 0, result.stdout + result.stderr

    made = built_once("crash-safety-recorded-s3", build)
    shutil.copytree(made / "first", tmp_path / "first")
    (tmp_path / "reports").mkdir()
    for part in (made / "reports").glob("history.sqlite*"):  # the database (and any journal)
        shutil.copy2(part, tmp_path / "reports" / part.name)
    history = tmp_path / "reports" / "history.sqlite"
    assert len(_history_runs(history)) == 1
    return history


def test_a_history_locked_at_the_end_is_waited_for_then_the_run_fails_unrecorded(
        run_cli, tmp_path, recorded_once):
    with _holding(recorded_once, "IMMEDIATE"):  # another run committing: reads still work
        result = run_cli(*S3, "--out", tmp_path / "run", "--history-wait", "2")
    assert result.returncode == 1, result.stdout + result.stderr
    assert f"the history {Path('reports') / 'history.sqlite'} is locked by another process" \
        in result.stderr
    assert "waiting up to 2 s" in result.stderr
    assert "the run was not recorded" in result.stderr and "after waiting 2 s" in result.stderr
    assert "history: NOT RECORDED" in result.stdout and "gate: FAIL (exit 1)" in result.stdout
    document = json.loads((tmp_path / "run" / "results.json").read_text())
    assert document["gate"]["verdict"] == "fail" and "summary" not in document
    assert document["gate"]["history"]["recorded"] is False
    assert "locked" in document["gate"]["history"]["error"]
    junit = ET.parse(tmp_path / "run" / "junit.xml").getroot()
    history_cases = junit.findall("testsuite[@name='history']/testcase/failure")
    assert len(history_cases) == 1 and int(junit.get("failures")) >= 1
    assert len(_history_runs(recorded_once)) == 1


def test_a_history_locked_before_the_run_is_an_input_error_and_nothing_runs(
        run_cli, tmp_path, recorded_once):
    with _holding(recorded_once, "EXCLUSIVE"):  # not even the baseline can be read
        result = run_cli(*S3, "--out", tmp_path / "run", "--history-wait", "1")
    assert result.returncode == 2, result.stdout + result.stderr
    assert "locked by another process" in result.stderr and "waiting up to 1 s" in result.stderr
    assert "--history" in result.stderr
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_while_the_run_is_recorded_waits_for_the_whole_record(
        signum, tmp_path, recorded_once):
    """The history held by another process while the run records,
    a signal meanwhile.  The signal is held until the run is recorded and written."""
    env = {**os.environ, "CI": "1"}
    with _holding(recorded_once, "IMMEDIATE"):
        proc = subprocess.Popen([sys.executable, "-m", "hilqual.cli", *map(str, S3), "--out",
                                 str(tmp_path / "run"), "--history-wait", "60"], cwd=tmp_path,
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
        seen = []
        while not any("is locked by another process" in line for line in seen):
            line = proc.stderr.readline()
            assert line, "".join(seen)  # the process ended without waiting for the lock
            seen.append(line)
        proc.send_signal(signum)
        time.sleep(1.0)  # the signal arrives while the insert waits for the lock
    out, err = proc.communicate(timeout=120)
    err = "".join(seen) + err
    assert proc.returncode == 130, out + err
    assert f"signal {int(signum)} received while the run is being recorded" in err
    runs = _history_runs(recorded_once)
    assert len(runs) == 2  # the interrupted run is in the history, whole
    document = json.loads((tmp_path / "run" / "results.json").read_text())
    assert document["run_id"] == runs[1] and document["gate"]["history"]["recorded"] is True
    db = sqlite3.connect(recorded_once)
    metrics = db.execute("SELECT count(*) FROM metrics WHERE run_id = ?", (runs[1],)).fetchone()
    assert metrics[0] == sum(len(e["metrics"]) for e in document["experiments"])
    assert (tmp_path / "run" / "junit.xml").is_file()
    assert _temporaries(tmp_path) == []


class _FullDisk:
    """A history connection whose metric insert fails as SQLite does on a full disk, after
    the run's own row went in (so the test sees that row rolled back)."""

    def __init__(self, connection):
        object.__setattr__(self, "_connection", connection)

    def __getattr__(self, name):
        return getattr(self._connection, name)

    def __setattr__(self, name, value):
        setattr(self._connection, name, value)

    def executemany(self, sql, rows):
        if sql.startswith("INSERT INTO metrics"):
            raise sqlite3.OperationalError("database or disk is full")
        return self._connection.executemany(sql, rows)


def test_a_full_history_loses_no_recorded_run_and_the_gate_says_so(tmp_path, monkeypatch,
                                                                    capsys):
    """The fault injected at the write (the tmpfs test below is the real disk)."""
    from hilqual import store
    from hilqual.cli import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("CI", "1")
    args = [*map(str, S3), "--history", "h.sqlite"]
    assert main([*args, "--out", "first"]) == 0
    connect = store.connect
    monkeypatch.setattr(store, "connect", lambda *a, **k: _FullDisk(connect(*a, **k)))
    capsys.readouterr()
    assert main([*args, "--out", "run"]) == 1
    out, err = capsys.readouterr()
    assert "database or disk is full" in err and "history: NOT RECORDED" in out
    assert len(_history_runs(tmp_path / "h.sqlite")) == 1  # the run row was rolled back
    document = json.loads((tmp_path / "run" / "results.json").read_text())
    assert document["gate"]["verdict"] == "fail"
    assert "full" in document["gate"]["history"]["error"]
    assert _temporaries(tmp_path) == []


def _mount_tmpfs(folder: Path, size: str) -> bool:
    folder.mkdir()
    if os.geteuid() != 0:
        return False
    result = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs",
                             str(folder)], capture_output=True)
    return result.returncode == 0


def _fill(folder: Path) -> None:
    """Write zeros until the file system refuses a single byte more."""
    fd = os.open(folder / "filler", os.O_WRONLY | os.O_CREAT)
    try:
        for size in (1 << 16, 1):
            try:
                while True:
                    os.write(fd, b"\0" * size)
            except OSError:
                pass
    finally:
        os.close(fd)


def test_a_really_full_disk_leaves_no_half_file_and_keeps_the_history(run_cli, tmp_path):
    """A 4 MB tmpfs (where the test may mount one, else skipped; the injected fault above
    always runs): history and run folder on it, the disk filled, a second run."""
    disk = tmp_path / "disk"
    if not _mount_tmpfs(disk, "4m"):
        pytest.skip("cannot mount a tmpfs here (needs root and CAP_SYS_ADMIN)")
    try:
        history = disk / "history.sqlite"
        first = run_cli(*S3, "--out", disk / "first", "--history", history)
        assert first.returncode == 0, first.stdout + first.stderr
        _fill(disk)
        result = run_cli(*S3, "--out", disk / "run", "--history", history)
        assert result.returncode == 1, result.stdout + result.stderr
        assert "No space left on device" in result.stdout + result.stderr
        assert "not recorded" in result.stderr or "not in the history" in result.stderr
        assert len(_history_runs(history)) == 1
        assert _temporaries(disk) == []
        rows = len(read_trace_file(disk / "first" / "traces" / "S3-speed-step-short.parquet"))
        for trace in (disk / "run").rglob("*.parquet"):  # none, or each whole
            assert len(read_trace_file(trace)) == rows
        assert not (disk / "run" / "results.json").exists()
    finally:
        subprocess.run(["umount", str(disk)], check=False)


def test_links_placed_where_a_run_writes_are_replaced_not_followed(run_cli, tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    run = tmp_path / "run"
    (run / "traces").mkdir(parents=True)
    names = {"traces/S3-speed-step-short.parquet", "results.json", "junit.xml", "report.html",
             "report.pdf"}
    for name in names:
        target = outside / name.replace("/", "_")
        target.write_text("must stay")
        (run / name).symlink_to(target)
    result = run_cli("run-suite", "--catalogue", OK, "-k", "S3", "--seeds", "1",
                     "--out", run)
    assert result.returncode == 0, result.stdout + result.stderr
    assert all(p.read_text() == "must stay" for p in outside.iterdir())
    for name in names:
        assert (run / name).is_file() and not (run / name).is_symlink(), name
    assert _temporaries(tmp_path) == []


def test_a_traces_folder_that_is_a_link_is_refused_before_anything_runs(run_cli, tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "traces").symlink_to(outside)
    result = run_cli(*S3, "--out", tmp_path / "run")
    assert result.returncode == 2, result.stdout + result.stderr
    assert "traces/ is a symbolic link" in result.stderr and "--out" in result.stderr
    assert list(outside.iterdir()) == [] and not (tmp_path / "reports").exists()
