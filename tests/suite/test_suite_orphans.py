"""``kill -9`` of a ``--jobs 2`` run-suite or sweep leaves no worker running: each worker asks
the kernel for SIGKILL when its parent dies (PR_SET_PDEATHSIG, hilqual.executors)."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="reads /proc; the watchdog elsewhere is not tested")


def _children(pid: int) -> set[int]:
    found = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found |= {int(c) for c in (task / "children").read_text().split()}
        except OSError:
            pass
    return found


def _running(pid: int) -> bool:
    """Alive and not a zombie (a dead child nobody has reaped yet)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _kill_and_check(command, cwd):
    env = {**os.environ, "CI": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "hilqual.cli", *map(str, command)], cwd=cwd,
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 240
        workers: set[int] = set()
        while len(workers) < 2 and time.monotonic() < deadline and proc.poll() is None:
            workers = _children(proc.pid)
            time.sleep(0.05)
        assert len(workers) >= 2, "the pool's workers never started"
        time.sleep(0.5)  # the workers are computing
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 10  # the kernel's SIGKILL is immediate; 10 s of slack
        while any(_running(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        left = [w for w in workers if _running(w)]
    finally:
        proc.kill()
    for w in left:  # clean up before failing
        os.kill(w, signal.SIGKILL)
    assert left == [], f"workers {left} outlived their killed parent"


def test_kill_9_of_run_suite_jobs_2_leaves_no_worker(tmp_path):
    _kill_and_check(["run-suite", "--jobs", "2", "--seeds", "1", "--no-report",
                     "--out", tmp_path / "run"], tmp_path)


def test_kill_9_of_a_sweep_jobs_2_leaves_no_worker(tmp_path):
    spec = tmp_path / "sweep.toml"
    spec.write_text(textwrap.dedent('''
        experiment = "S3-speed-step"
        samples = 400
        [parameters]
        "rig.motor.rotor_inertia" = { dist = "uniform", low = 8e-3, high = 12e-3, unit = "kg*m^2" }
    '''))
    _kill_and_check(["sweep", spec, "--jobs", "2", "--no-plots", "--out", tmp_path / "sweep"],
                    tmp_path)


def test_a_killed_worker_makes_its_tasks_errors_and_the_run_goes_on(tmp_path):
    """The other way round: a worker dies (``kill -9``, the OOM killer); the tasks without a
    result become errors saying so, and the run still writes its verdicts."""
    import json

    env = {**os.environ, "CI": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "hilqual.cli", "run-suite", "--jobs", "2",
                             "--seeds", "1", "--no-report", "--out", str(tmp_path / "run")],
                            cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 240
        workers: set[int] = set()
        while not workers and time.monotonic() < deadline and proc.poll() is None:
            workers = _children(proc.pid)
            time.sleep(0.05)
        assert workers, "the pool's workers never started"
        time.sleep(0.5)
        os.kill(sorted(workers)[0], signal.SIGKILL)
        out, err = proc.communicate(timeout=300)
    finally:
        left = _children(proc.pid) if proc.poll() is None else set()
        proc.kill()
        for w in left:
            os.kill(w, signal.SIGKILL)
    assert proc.returncode == 1, out + err
    document = json.loads((tmp_path / "run" / "results.json").read_text())
    died = [e["id"] for e in document["experiments"]
            if e["error"] and "a worker process died" in e["error"]]
    assert died, [e["error"] for e in document["experiments"]]
    assert "a worker process died" in out
