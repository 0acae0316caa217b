"""Shared fixtures of the identification tests: a small figures file on the S3 speed step (3 s
simulated, ~0.03 s per run) whose S3 band the nominal twin misses, and a spec writer."""

from __future__ import annotations

from pathlib import Path

import pytest

from identify_helpers import small_figures


@pytest.fixture(scope="session")
def s3_figures(tmp_path_factory) -> Path:
    """S3 settling band 45 ms ± 1 %: the nominal twin (33 ms) misses it, a slower torque loop
    meets it; the objective is not zero at the start."""
    return small_figures(tmp_path_factory.mktemp("figures") / "s3.toml",
                         {"approx": 0.045, "tolerance": 0.01})


@pytest.fixture
def write_spec(tmp_path):
    def write(text: str, name: str = "spec.toml") -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return write
