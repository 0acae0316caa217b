"""Fixtures of the adapter tests: known-answer FMUs (built once per session) and catalogue
experiments (the thesis rig is the session-wide ``rig`` of tests/conftest.py)."""

from pathlib import Path

import pytest

from fmu_models import build_fmu
from hilqual.catalogue.loader import load_experiment

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


@pytest.fixture(scope="session")
def experiments_dir():
    """The bundled catalogue folder."""
    return EXPERIMENTS


def shared_fmu(built_once, name: str, **spec) -> Path:
    """An FMU built once per test session (shared by the pytest-xdist workers, read only)."""
    folder = built_once(f"fmu-{name}", lambda folder: build_fmu(folder, **spec))
    (fmu,) = folder.glob("*.fmu")
    return fmu


# pythonfmu imports each model's script as a module named after it, once per process:
# every variant needs its own class name.
@pytest.fixture(scope="session")
def fmu2(built_once):
    return shared_fmu(built_once, "fmi2", version="2.0", class_name="KnownRig2")


@pytest.fixture(scope="session")
def fmu3(built_once):
    return shared_fmu(built_once, "fmi3", version="3.0", class_name="KnownRig3")


@pytest.fixture(scope="session")
def fmu_speed_only(built_once):
    """An FMU without pressure outputs: their columns are absent from its traces."""
    return shared_fmu(built_once, "speed_only", version="2.0", class_name="SpeedOnlyRig",
                      outputs=("speed_meas_a_rad_s", "speed_meas_b_rad_s", "torque_cmd_a_nm"))


@pytest.fixture(scope="session")
def experiment():
    cache = {}

    def load(experiment_id: str):
        if experiment_id not in cache:
            cache[experiment_id] = load_experiment(EXPERIMENTS / f"{experiment_id}.toml")
        return cache[experiment_id]

    return load
