"""The metric kinds are one table (hilqual.qualify.kinds.METRIC_KINDS): the catalogue, the
measuring layer and the clipping check read it, so a new kind is one entry."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from hilqual.catalogue.loader import load_experiment
from hilqual.paths import DEFAULT_CATALOGUE
from hilqual.qualify.kinds import METRIC_KINDS, MetricKind
from hilqual.qualify.measure import measure
from hilqual.qualify.options import MeanOptions
from hilqual.qualify.rigview import RigView
from hilqual.units import PSI_PA

README = Path(__file__).resolve().parents[2] / "experiments" / "README.md"


def _with_metric_kind(tmp_path: Path, kind: str) -> Path:
    """The S3 experiment in a catalogue of its own, its first metric of ``kind``."""
    text = (DEFAULT_CATALOGUE / "S3-speed-step.toml").read_text(encoding="utf-8")
    head, metrics = text.split("[[metrics]]", 1)
    folder = tmp_path / "catalogue"
    folder.mkdir()
    path = folder / "S3-speed-step.toml"
    path.write_text(head + "[[metrics]]" + metrics.replace('kind = "step"', f'kind = "{kind}"', 1),
                    encoding="utf-8")
    return path


def test_an_unknown_metric_kind_exits_2_naming_the_file_and_the_key(tmp_path):
    path = _with_metric_kind(tmp_path, "stepp")
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "hilqual.cli", "run-suite", "--catalogue",
                           str(path.parent), "--no-report", "--out", str(out)],
                          capture_output=True, text=True, cwd=tmp_path, env={"CI": "1", "PATH": ""})
    assert done.returncode == 2, done.stderr
    assert str(path) in done.stderr and "'metrics[0].kind'" in done.stderr
    assert "unknown metric kind 'stepp'; did you mean 'step'?" in done.stderr
    assert not out.exists()


def test_the_documented_kinds_are_the_registry():
    section = README.read_text(encoding="utf-8").split("## Metric kinds", 1)[1].split("##", 1)[0]
    listed = re.findall(r"`([a-z_]+)`", section.split("—", 1)[0])
    assert listed == list(METRIC_KINDS)
    for name, kind in METRIC_KINDS.items():
        assert kind.name == name and callable(kind.measure) and callable(kind.reads)
        assert kind.options.model_validate  # a pydantic options model


NEW_KIND_EXPERIMENT = """
id = "U1-pressure-range"
title = "A lab's own metric kind: the range of the measured pressure over a window"
duration = "2 s"

[ports.a]
mode = "pressure"
reference = { kind = "hold", value = "300 psi" }

[ports.b]
mode = "speed"
reference = { kind = "hold", value = "0 normalized" }

[[metrics]]
name = "pressure_range_psi"
kind = "window_range"
output = "pressure_a_pa"
window = ["0.5 s", "1.5 s"]
"""


def test_a_new_kind_is_one_entry_in_the_registry(tmp_path, monkeypatch):
    """A kind of one's own -- the range of the output over the window, in SI -- added by one
    registry entry (an options model of an existing shape, a function), then loaded and
    measured like any other: its value converted to the unit of its name (Pa -> psi)."""
    def window_range(spec, ctx):
        y = ctx.column(spec.output)[ctx.mask(spec.window)]
        return float(np.max(y) - np.min(y))

    monkeypatch.setitem(METRIC_KINDS, "window_range",
                        MetricKind("window_range", MeanOptions, window_range))
    path = tmp_path / "U1-pressure-range.toml"
    path.write_text(NEW_KIND_EXPERIMENT, encoding="utf-8")
    experiment = load_experiment(path)
    t = np.arange(0.0, 2.0, 1e-3)
    trace = pd.DataFrame({"time_s": t, "pressure_a_pa": 2e6 + 1e5 * np.sin(t)})
    measured = measure(experiment, trace, RigView("test", torque_limit=19.5))
    inside = (t >= 0.5) & (t <= 1.5)
    np.testing.assert_allclose(measured["pressure_range_psi"].value,
                               1e5 * np.ptp(np.sin(t[inside])) / PSI_PA, rtol=1e-9)
    assert measured["pressure_range_psi"].unit == "psi"
