"""hilqual.fileio: atomic writes that never follow a link they did not create, and reads that
refuse FIFOs and devices instead of waiting on them."""

import errno
import os
import threading

import numpy as np
import pytest

from hilqual.fileio import (NotARegularFile, atomic_file, output_folder_problem, read_regular,
                            read_regular_text, write_atomic)


def _temporaries(folder):
    return [p.name for p in folder.iterdir() if p.name.endswith(".tmp")]


def test_write_atomic_replaces_a_preplaced_symlink_and_leaves_its_target_alone(tmp_path):
    outside = tmp_path / "outside.txt"
    outside.write_text("precious")
    run = tmp_path / "run"
    run.mkdir()
    (run / "results.json").symlink_to(outside)
    write_atomic(run / "results.json", "{}\n")
    assert outside.read_text() == "precious"
    assert not (run / "results.json").is_symlink()
    assert (run / "results.json").read_text() == "{}\n"
    assert oct((run / "results.json").stat().st_mode & 0o777) == oct(0o644)


def test_a_failing_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "trace.csv"
    path.write_text("old, whole\n")
    with pytest.raises(OSError, match="No space"):
        with atomic_file(path, "w") as handle:
            handle.write("half of a new tr")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert path.read_text() == "old, whole\n"
    assert _temporaries(tmp_path) == []


def test_an_interrupt_during_a_write_leaves_no_file(tmp_path):
    path = tmp_path / "new.csv"
    with pytest.raises(KeyboardInterrupt):
        with atomic_file(path, "wb") as handle:
            np.savetxt(handle, np.ones((10, 3)))
            raise KeyboardInterrupt
    assert not path.exists() and _temporaries(tmp_path) == []


def test_bytes_and_text(tmp_path):
    write_atomic(tmp_path / "a.bin", b"\x00\xff")
    write_atomic(tmp_path / "b.txt", "≤ ≈ −")
    assert (tmp_path / "a.bin").read_bytes() == b"\x00\xff"
    assert (tmp_path / "b.txt").read_text(encoding="utf-8") == "≤ ≈ −"


def test_read_regular_refuses_a_fifo_at_once(tmp_path):
    fifo = tmp_path / "x.toml"
    os.mkfifo(fifo)
    done = threading.Event()
    outcome = {}

    def read():
        try:
            read_regular(fifo)
        except NotARegularFile as exc:
            outcome["error"] = str(exc)
        done.set()

    threading.Thread(target=read, daemon=True).start()
    # a blocking open of a FIFO without a writer would never return; 10 s is only a guard
    assert done.wait(10.0), "reading a FIFO blocked"
    assert "FIFO" in outcome["error"]


def test_read_regular_refuses_a_folder_and_a_device(tmp_path):
    with pytest.raises(NotARegularFile, match="folder"):
        read_regular(tmp_path)
    with pytest.raises(NotARegularFile, match="device"):
        read_regular("/dev/null")


def test_read_regular_text_is_strict_utf8(tmp_path):
    (tmp_path / "latin1.toml").write_bytes('title = "Temp. 30 °C"'.encode("latin-1"))
    with pytest.raises(UnicodeDecodeError):
        read_regular_text(tmp_path / "latin1.toml")


def test_output_folder_problem(tmp_path):
    (tmp_path / "file").write_text("x")
    assert output_folder_problem(tmp_path / "new" / "deeper") is None
    assert output_folder_problem(tmp_path) is None
    assert output_folder_problem(tmp_path / "file") == "is a file, not a folder"
    assert "cannot be created" in output_folder_problem(tmp_path / "file" / "sub")
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    assert "not a folder" in output_folder_problem(tmp_path / "dangling")
    assert not (tmp_path / "new").exists()  # nothing was created
