"""Shared fixtures of the sweep tests: a short experiment (S3, 1.6 s) and a sweep spec over it."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

#: a few samples of a short experiment keep the tests fast (S3 speed step: 1.6 s simulated)
SPEC_TEXT = textwrap.dedent('''
    title = "test sweep"
    experiment = "S3-speed-step"
    samples = 6
    seed = 3

    [parameters]
    "rig.hose.bulk_modulus" = { dist = "lognormal", median = 0.9e9, sigma = 0.3, low = 0.4e9, high = 1.4e9, unit = "Pa" }
    "rig.gear_motor.coulomb_torque" = { dist = "normal", mean = 0.25, std = 0.1, low = 0.1, high = 0.5, unit = "N*m" }
    "rig.motor.rotor_inertia" = { dist = "uniform", low = 8e-3, high = 12e-3, unit = "kg*m^2" }
    "setup.oil_temperature" = { dist = "uniform", low = 25, high = 43, unit = "degC" }

    [[criteria]]
    metric = "settling_time_s"
    band = { at_most = 0.05 }
''')


@pytest.fixture(scope="session")
def spec_text() -> str:
    return SPEC_TEXT


@pytest.fixture
def spec_file(tmp_path: Path) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(SPEC_TEXT, encoding="utf-8")
    return path


@pytest.fixture
def write_spec(tmp_path: Path):
    """Write a spec with some lines replaced: ``write_spec({"samples = 6": "samples = 0"})``."""

    def write(replace: dict[str, str], name: str = "bad.toml") -> Path:
        text = SPEC_TEXT
        for old, new in replace.items():
            assert old in text, old
            text = text.replace(old, new)
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return write


@pytest.fixture(scope="session")
def finished_sweep(built_once):
    """One finished run of SPEC_TEXT (2 workers, traces kept) shared by the output tests."""
    from hilqual.cli import main

    def build(folder):
        spec = folder / "sweep.toml"
        spec.write_text(SPEC_TEXT, encoding="utf-8")
        assert main(["sweep", str(spec), "--out", str(folder / "out"), "--keep-traces",
                     "--jobs", "2"]) == 0

    return built_once("sweep-finished", build) / "out"
