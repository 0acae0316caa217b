"""What a sweep writes: summary.json, plots, traces on request; and the analysis functions."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from hilqual.cli import main
from hilqual.rig import load_rig
from hilqual.sweep.analysis import pass_probability, spearman_ranking


@pytest.fixture(scope="module")
def finished(finished_sweep):
    return finished_sweep


def test_summary_document(finished):
    summary = json.loads((finished / "summary.json").read_text())
    assert summary["experiment"] == "S3-speed-step"
    assert summary["samples"] == {"total": 6, "done": 6, "errors": 0, "grid_points": 1,
                                  "per_grid_point": 6}
    settling = summary["metrics"]["settling_time_s"]
    assert settling["unit"] == "s" and settling["n"] == 6
    assert settling["min"] <= settling["p05"] <= settling["p50"] <= settling["p95"] <= settling["max"]
    names = [c["name"] for c in summary["criteria"]]
    assert "S3:settling_time_s" in names and "sweep:settling_time_s" in names
    for criterion in summary["criteria"]:
        assert criterion["pass"] + criterion["fail"] + criterion["error"] == criterion["n"] == 6
        low, high = criterion["ci"]
        assert low <= criterion["probability"] <= high
        assert criterion["ci_method"].startswith("Clopper-Pearson")
    ranking = summary["sensitivity"]["settling_time_s"]
    assert {r["parameter"] for r in ranking} == set(summary["parameters"])
    rhos = [abs(r["spearman_rho"] or 0) for r in ranking]
    assert rhos == sorted(rhos, reverse=True)


def test_plots_are_written_as_png_and_svg(finished):
    for name in ("metrics", "pass_probability", "sensitivity"):
        assert (finished / "plots" / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
        assert "<svg" in (finished / "plots" / f"{name}.svg").read_text()[:2000]


def test_traces_only_when_asked(finished, tmp_path, spec_text):
    traces = sorted((finished / "traces").glob("sample_*.csv"))
    assert [p.name for p in traces] == [f"sample_{i:06d}.csv" for i in range(6)]
    assert pd.read_csv(traces[0]).columns[0] == "time_s"
    spec = tmp_path / "s.toml"
    spec.write_text(spec_text, encoding="utf-8")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--samples", "1",
                 "--no-plots"]) == 0
    assert not (tmp_path / "o" / "traces").exists()
    assert not (tmp_path / "o" / "plots").exists()


def test_a_rig_with_overrides_equals_the_file_loaded_with_them():
    """RigParameters.with_overrides parses only the changed values: it must give what the full
    loader gives (values, hash, texts, sources)."""
    rig = load_rig()
    overrides = {"hose.bulk_modulus": "712345678.9 Pa", "sensors.pressure_noise": "0.003 dimensionless"}
    fast = rig.with_overrides(overrides)
    full = load_rig(None, overrides)
    assert fast.sha256 == full.sha256
    assert {s: dict(v) for s, v in fast.values.items()} == {s: dict(v) for s, v in full.values.items()}
    assert dict(fast.texts) == dict(full.texts) and dict(fast.sources) == dict(full.sources)
    assert rig.with_overrides({}) is rig


def test_clopper_pearson_known_values():
    """k = n = 1000 → lower bound (0.025)^(1/1000) = 0.99631 (the exact interval's closed form)."""
    result = pass_probability(1000, 1000)
    assert result["probability"] == 1.0
    np.testing.assert_allclose(result["ci"], [0.025 ** (1 / 1000), 1.0], rtol=1e-9)
    none = pass_probability(0, 20)
    np.testing.assert_allclose(none["ci"], [0.0, 1 - 0.025 ** (1 / 20)], rtol=1e-9)
    half = pass_probability(5, 10)
    np.testing.assert_allclose(half["ci"], [stats.beta.ppf(0.025, 5, 6), stats.beta.ppf(0.975, 6, 5)],
                               rtol=1e-9)
    assert pass_probability(0, 0) == {"probability": None, "ci": [None, None]}


def test_spearman_ranking_finds_the_driver():
    rng = np.random.default_rng(0)
    x = rng.uniform(size=(200, 3))
    metric = np.exp(4 * x[:, 1]) + 0.2 * x[:, 2] + np.where(np.arange(200) % 17 == 0, np.nan, 0)
    ranking = spearman_ranking({"a": x[:, 0], "b": x[:, 1], "c": x[:, 2]}, metric)
    assert [r["parameter"] for r in ranking][0] == "b"
    assert ranking[0]["spearman_rho"] > 0.95 and ranking[0]["n"] == 200 - 12
    constant = spearman_ranking({"a": np.ones(10)}, np.arange(10.0))
    assert constant[0]["spearman_rho"] is None and not math.isnan(constant[0]["n"])
