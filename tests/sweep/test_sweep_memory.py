"""A sweep's processes keep freed large blocks in the heap (glibc), and say so once."""

from __future__ import annotations

import ctypes
import subprocess
import sys

import pytest

from hilqual.sweep import memory

_GLIBC = sys.platform.startswith("linux") and hasattr(ctypes.CDLL(None), "gnu_get_libc_version")


@pytest.mark.skipif(not _GLIBC, reason="mallopt is glibc's")
def test_glibc_takes_both_settings_and_a_second_call_changes_nothing():
    code = ("from hilqual.sweep.memory import keep_freed_memory as k; "
            "print(k(), k())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["True", "True"]


def test_without_glibc_nothing_is_set(monkeypatch):
    monkeypatch.setattr(memory, "_DONE", [])
    monkeypatch.setattr(memory.sys, "platform", "darwin")
    assert memory.keep_freed_memory() is False
    assert memory._DONE == [False]
