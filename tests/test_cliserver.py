"""The tests' command-line server (tests/cliserver.py) gives what a fresh interpreter gives:
the same exit code, standard output and error, working folder and environment."""

import os
import sys

import pytest

import cliserver

CALLS = [("list",), ("--version",), ("no-such-command",), ("run-suite", "--jobs", "0"),
         ("report", "absent-run")]


@pytest.mark.parametrize("args", CALLS, ids=lambda a: " ".join(a))
def test_a_forked_call_is_a_fresh_interpreter_call(args, tmp_path, monkeypatch):
    forked = cliserver.hilqual(*args, cwd=tmp_path)
    monkeypatch.setenv(cliserver.FRESH, "1")
    fresh = cliserver.hilqual(*args, cwd=tmp_path)
    assert (forked.returncode, forked.stdout, forked.stderr) == \
        (fresh.returncode, fresh.stdout, fresh.stderr)


def test_the_call_runs_in_its_folder_with_its_environment_and_streams(tmp_path):
    (tmp_path / "test_child.py").write_text(
        "import os, sys\n"
        "def test_it():\n"
        f"    assert os.getcwd() == {str(tmp_path)!r}\n"
        "    assert os.environ['HILQUAL_TESTS_PROBE'] == 'here' and os.environ['CI'] == '1'\n"
        "    assert sys.stdin.read() == ''\n"
        "    print('to the error stream', file=sys.stderr)\n"
        "    assert False, 'the exit code'\n", encoding="utf-8")
    done = cliserver.pytest("-p", "no:cacheprovider", "-s", "test_child.py", cwd=tmp_path,
                            env={"HILQUAL_TESTS_PROBE": "here"})
    assert done.returncode == 1
    assert "AssertionError: the exit code" in done.stdout, done.stdout
    assert "to the error stream" in done.stderr
    assert "HILQUAL_TESTS_PROBE" not in os.environ   # the caller's is untouched


def test_a_changed_import_time_setting_runs_fresh(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(cliserver.subprocess, "run",
                        lambda argv, **kw: calls.append(argv) or cliserver.subprocess
                        .CompletedProcess(argv, 0, "", ""))
    cliserver.hilqual("list", cwd=tmp_path, env={"HILQUAL_CACHE_DIR": str(tmp_path)})
    assert calls == [[sys.executable, "-m", "hilqual.cli", "list"]]


def test_a_timeout_kills_the_call_and_the_server_serves_on(tmp_path):
    with pytest.raises(cliserver.subprocess.TimeoutExpired):
        cliserver.hilqual("run-suite", "--no-report", "--out", tmp_path / "run", cwd=tmp_path,
                          timeout=0.5)
    assert cliserver.hilqual("--version", cwd=tmp_path).returncode == 0


def test_a_write_to_a_closed_pipe_is_an_error_not_a_signal(tmp_path):
    """Python's start-up ignores SIGPIPE: a write to a pipe whose reader is gone raises
    BrokenPipeError (the report's PDF processes rely on it), it does not kill the process."""
    (tmp_path / "test_pipe.py").write_text(
        "import os\n"
        "def test_it():\n"
        "    r, w = os.pipe()\n"
        "    os.close(r)\n"
        "    try:\n"
        "        os.write(w, b'x')\n"
        "    except BrokenPipeError:\n"
        "        return\n"
        "    raise AssertionError('no BrokenPipeError')\n", encoding="utf-8")
    done = cliserver.pytest("-p", "no:cacheprovider", "test_pipe.py", cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
