"""Fixtures of the plugin tests: the known-answer FMU of tests/adapters and a small catalogue
whose verdicts on it give every pytest outcome the plugin has."""

import sys
from pathlib import Path

import pytest

# the FMU builder and the command-line helpers live with the adapter tests
ADAPTERS = Path(__file__).resolve().parents[1] / "adapters"
if str(ADAPTERS) not in sys.path:
    sys.path.insert(0, str(ADAPTERS))

from cli_runs import copy_catalogue  # noqa: E402
from fmu_models import build_fmu  # noqa: E402

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def _k3_only_narrowed(text: str) -> str:
    """S1's chirp with only the K3 criterion, narrowed to >= 12 Hz: the known rig's 11.46 Hz
    fails it (a requirement: the gate counts it)."""
    text = text.replace('figures = ["S1", "S2", "K3"]', 'figures = ["K3"]')
    text = text.replace('[[criteria]]\nfigure = "S1"\nmetric = "bandwidth_90deg_hz"\n', "")
    text = text.replace('[[criteria]]\nfigure = "S2"\nmetric = "torque_share_at_bandwidth_pct"\n', "")
    return text.replace('figure = "K3"\nmetric = "bandwidth_90deg_hz"',
                        'figure = "K3"\nmetric = "bandwidth_90deg_hz"\nband = { at_least = 12.0 }')


def _expected_unfit(text: str) -> str:
    """S3's step declared expected_unfit: its healthy record is an unexpected pass (counted)."""
    return text.replace('figures = ["S3", "S4", "R5"]',
                        'figures = ["S3", "S4", "R5"]\nexpected_unfit = "a plugin test (no page)"')


@pytest.fixture(scope="session")
def plugin_catalogue(tmp_path_factory):
    """S1, S3, P4 as bundled; K3 narrowed (a counted failure); S3 expected_unfit (an xpass).
    On the known rig: passes, fidelity misses (S2, S3, S4, R5), one counted failure each."""
    return copy_catalogue(EXPERIMENTS, tmp_path_factory.mktemp("plugin_catalogue"),
                          ["P4-pressure-chirp-flow", "S1-speed-chirp", "S3-speed-step"],
                          edits={"K3-narrow-speed-chirp": ("S1-speed-chirp", _k3_only_narrowed),
                                 "S3-unfit-speed-step": ("S3-speed-step", _expected_unfit)})


@pytest.fixture(scope="session")
def plugin_fmu(built_once):
    # pythonfmu imports the model script by its class name once per process: a name of its own
    folder = built_once("fmu-plugin", lambda folder: build_fmu(folder, version="2.0",
                                                                class_name="PluginRig"))
    (fmu,) = folder.glob("*.fmu")
    return fmu
