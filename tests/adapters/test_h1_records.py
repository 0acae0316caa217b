"""Requirement H1 on rigs that cannot run quiet: an FMU and recorded runs are judged on their
record, with a floor of 1 % of the sensor's full scale (H1's figures.toml row)."""

import numpy as np
import pandas as pd
import pytest

from cli_runs import copy_catalogue, save_recording
from hilqual.adapters import FmuAdapter, export_stimuli, make_adapter
from hilqual.metrics.health import RECORD_SHARE_ALONE
from hilqual.suite.runner import run_experiment
from hilqual.traceio import read_trace
from hilqual.units import psi_to_pa

ID = "P1-pressure-step-pid"  # steps 500 -> 300 -> 500 psi, then a hold to the record's end
FULL_SCALE_PA = psi_to_pa(3000.0)  # the thesis rig's transducers (p. 33)


def _recording(stimulus: pd.DataFrame, extra: np.ndarray) -> pd.DataFrame:
    """A recording whose pressure follows its reference exactly, plus ``extra`` [Pa]."""
    reference = stimulus["ref_a"].to_numpy()
    return pd.DataFrame({"time_s": stimulus["time_s"], "ref_pressure_a_pa": reference,
                         "pressure_a_pa": reference + extra})


@pytest.fixture()
def folder(tmp_path, experiments_dir):
    catalogue = copy_catalogue(experiments_dir, tmp_path / "catalogue", (ID,))
    export_stimuli(tmp_path / "traces", catalogue_dir=catalogue)
    return tmp_path / "traces"


def _health(folder, experiment, extra_of_time):
    stimulus = read_trace(folder / f"{ID}.stimulus.csv")
    t = stimulus["time_s"].to_numpy()
    save_recording(_recording(stimulus, extra_of_time(t)), folder / f"{ID}.csv")
    adapter = make_adapter(f"traces:{folder}")
    assert not adapter.runs_quiet and adapter.quiet() is None
    run = run_experiment(experiment(ID), adapter, seed=0)
    assert run.quiet is None
    return run.health


def test_a_recorded_sinusoid_of_2_percent_full_scale_fails_h1(folder, experiment):
    health = _health(folder, experiment,
                     lambda t: 0.02 * FULL_SCALE_PA * np.cos(2 * np.pi * 4.0 * t))
    problem, = health.problems
    assert (problem.check, problem.signal) == ("oscillation", "pressure_a_pa")
    check, = [c for c in health.decay if c.signal == "pressure_a_pa"]
    assert check.record == "record" and not check.passed
    np.testing.assert_allclose(check.floor, RECORD_SHARE_ALONE * FULL_SCALE_PA)
    # a cosine of whole periods in each 1 s window has no least-squares slope there: its
    # envelope is its amplitude (to within one sample of asymmetry)
    np.testing.assert_allclose(check.envelope_last, 0.02 * FULL_SCALE_PA, rtol=5e-3)


def test_the_same_records_noise_alone_passes_h1(folder, experiment):
    rng = np.random.default_rng(0)
    # broadband noise of an envelope of 0.5 % of full scale (uniform: its half peak-to-peak)
    health = _health(folder, experiment,
                     lambda t: 0.005 * FULL_SCALE_PA * rng.uniform(-1.0, 1.0, t.size))
    assert health.passed, health.reason
    check, = [c for c in health.decay if c.signal == "pressure_a_pa"]
    assert check.record == "record" and check.envelope_last <= check.floor


def test_an_fmu_is_judged_on_its_record(fmu2, experiment):
    adapter = FmuAdapter(fmu2)
    assert not adapter.runs_quiet and adapter.quiet() is None
    run = run_experiment(experiment("S3-speed-step"), adapter, seed=0)
    assert run.quiet is None and run.health.decay
    assert {c.record for c in run.health.decay} == {"record"}
    speeds = [c for c in run.health.decay if c.signal.startswith("speed_meas")]
    nominal = adapter.parameters["motor.nominal_speed"]
    np.testing.assert_allclose([c.floor for c in speeds], RECORD_SHARE_ALONE * nominal)
