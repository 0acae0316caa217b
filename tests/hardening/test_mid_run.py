"""What a run leaves when something happens in the middle of it: a worker killed while it
writes a trace, Ctrl-C while a worker writes one, the run folder's ``traces/`` or the run
folder itself swapped for a symbolic link between two tasks.  No temporary file is left and
nothing is written outside ``--out``.

Each case runs the command line in-process with the trace writer wrapped (the pool's
workers are forked: they inherit the wrapper).
"""

from __future__ import annotations

import json
import os
import signal
import tempfile
import time
from pathlib import Path

import pytest

OK = Path(__file__).resolve().parents[1] / "suite" / "data" / "ok"
#: two experiments, so --jobs 2 starts a pool
SUITE = ["run-suite", "--catalogue", str(OK), "--seeds", "1", "--no-report"]


@pytest.fixture
def cli(tmp_path, monkeypatch, capsys):
    from hilqual.cli import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("CI", "1")

    def run(*argv):
        code = main([str(a) for a in [*SUITE, "--out", tmp_path / "run", "--history",
                                      tmp_path / "h.sqlite", *argv]])
        return code, capsys.readouterr()
    return run


def _half_written(path) -> None:
    """What a write cut short leaves: a temporary file beside ``path`` with part of a trace."""
    folder = Path(path).parent
    folder.mkdir(parents=True, exist_ok=True)
    fd, _ = tempfile.mkstemp(prefix=f".{Path(path).name}.", suffix=".tmp", dir=folder)
    os.write(fd, b"time_s,speed_meas_a_rad_s\n0,0\n0.001,")
    os.close(fd)


def _wrap_writer(monkeypatch, action) -> None:
    import hilqual.suite.runner as runner

    real = runner.write_trace
    parent = os.getpid()

    def writer(trace, path, *args, **kwargs):
        action(path, os.getpid() != parent)
        return real(trace, path, *args, **kwargs)

    monkeypatch.setattr(runner, "write_trace", writer)


def _leftovers(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*.tmp"))


def test_a_worker_killed_while_writing_a_trace_leaves_no_temporary_file(cli, monkeypatch,
                                                                        tmp_path):
    def die(path, in_worker):
        if in_worker and "S3" in str(path):
            _half_written(path)
            os.kill(os.getpid(), signal.SIGKILL)

    _wrap_writer(monkeypatch, die)
    code, out = cli("--jobs", "2")
    assert code == 1, out.err
    assert "worker process died" in out.out
    assert _leftovers(tmp_path) == []
    assert (tmp_path / "run" / "results.json").is_file()


def test_ctrl_c_while_a_worker_writes_a_trace_leaves_no_temporary_file(cli, monkeypatch,
                                                                        tmp_path):
    def interrupt(path, in_worker):
        if in_worker:
            _half_written(path)
            os.kill(os.getppid(), signal.SIGINT)
            time.sleep(60)  # still writing when the run is stopped

    _wrap_writer(monkeypatch, interrupt)
    start = time.monotonic()
    code, out = cli("--jobs", "2")
    assert code == 130, out.err
    assert time.monotonic() - start < 50
    assert _leftovers(tmp_path) == []
    assert not (tmp_path / "run" / "results.json").exists()


def _swap_for_a_link(target: Path, elsewhere: Path) -> None:
    elsewhere.mkdir(exist_ok=True)
    (elsewhere / "traces").mkdir(exist_ok=True)
    target.rename(target.with_name(target.name + ".moved"))
    target.symlink_to(elsewhere)


@pytest.mark.parametrize("swapped", ["run/traces", "run"])
def test_a_folder_swapped_for_a_link_mid_run_gets_nothing_through_it(cli, monkeypatch,
                                                                     tmp_path, swapped):
    calls = []

    def swap(path, in_worker):
        calls.append(path)
        if len(calls) == 2:
            _swap_for_a_link(tmp_path / swapped, tmp_path / "elsewhere")

    _wrap_writer(monkeypatch, swap)
    code, out = cli("--jobs", "1")
    assert len(calls) >= 2  # the traces after the swap: each refused (the quiet re-runs' too)
    assert code in (0, 1), out.err  # the experiment errs; the gate counts required ones only
    if swapped == "run":  # results.json and junit.xml are not written through it either
        assert "symbolic link" in out.err and "cannot write junit.xml" in out.err, out.err
    else:  # the task that met the link errs, saying why
        results = json.loads((tmp_path / "run" / "results.json").read_text())
        errors = [e.get("error") or "" for e in results["experiments"]]
        assert any("symbolic link" in e and "nothing is written through it" in e
                   for e in errors), errors
    everything = sorted(p.name for p in (tmp_path / "elsewhere").rglob("*"))
    assert everything == ["traces"], everything
    assert _leftovers(tmp_path) == []
