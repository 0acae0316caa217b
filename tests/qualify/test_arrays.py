"""TraceArrays: a trace's columns as contiguous read-only arrays, read once, with the values
of the frame; a run's metrics and H1 read them through one."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hilqual.qualify.arrays import TraceArrays


def _strided_trace(n: int = 500) -> pd.DataFrame:
    """A frame as the twin makes it: columns that are strides through rows written one by one."""
    rows = np.random.default_rng(4).normal(size=(n, 6))
    rows[:, 0] = np.arange(n) * 1e-3
    trace = pd.DataFrame(rows, columns=["time_s", "a", "b", "c", "d", "e"], copy=False)
    assert not trace["a"].to_numpy().flags.c_contiguous
    return trace


def test_columns_are_contiguous_read_only_copies_of_the_frames_values():
    trace = _strided_trace()
    arrays = TraceArrays(trace)
    a = arrays["a"]
    assert a.flags.c_contiguous and not a.flags.writeable
    np.testing.assert_array_equal(a, trace["a"].to_numpy())
    assert arrays["a"] is a  # read once
    assert "a" in arrays and "z" not in arrays and arrays.names == set(trace.columns)
    with pytest.raises(ValueError):
        a[0] = 1.0


def test_a_contiguous_column_is_the_frames_own_array():
    trace = pd.DataFrame({"time_s": np.arange(5.0), "a": np.ones(5)})
    values = trace["a"].to_numpy()
    assert values.flags.c_contiguous
    assert np.shares_memory(TraceArrays(trace)["a"], values)


def test_a_runs_metrics_and_health_read_one_set_of_arrays(monkeypatch):
    """run_experiment hands measure() and experiment_health() the same TraceArrays of its
    trace, and the metrics equal those measured without it."""
    from hilqual.catalogue.loader import load_experiment
    from hilqual.paths import DEFAULT_CATALOGUE
    from hilqual.qualify import arrays as arrays_module
    from hilqual.qualify.measure import measure
    from hilqual.rig import load_rig
    from hilqual.suite import runner

    made = []
    real = arrays_module.TraceArrays.__init__

    def counting(self, trace):
        made.append(id(trace))
        real(self, trace)

    monkeypatch.setattr(arrays_module.TraceArrays, "__init__", counting)
    s3 = load_experiment(DEFAULT_CATALOGUE / "S3-speed-step.toml")
    run = runner.run_experiment(s3, load_rig(), seed=0, quiet=None)
    assert made.count(id(run.trace)) == 1
    from hilqual.adapters import TwinAdapter, rig_view

    alone = measure(s3, run.trace, rig_view(TwinAdapter(load_rig())))
    assert {k: m.value for k, m in alone.items()} == {k: m.value for k, m in run.metrics.items()}
