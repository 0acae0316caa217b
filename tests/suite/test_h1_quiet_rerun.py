"""Requirement H1 on the twin: the limit-cycle check reads a quiet re-run of the experiment
(sensor noise, quantisation and gear ripple off, the record rig's own tables), which tells a
limit cycle from forced ripple and noise (H1's figures.toml row)."""

import numpy as np
import pytest

from hilqual.adapters import TwinAdapter
from hilqual.analysis.summary import analysis_document, default_time
from hilqual.catalogue.loader import load_experiment
from hilqual.catalogue.scenario import build_scenario
from hilqual.metrics.health import QUIET_FLOOR_PRESSURE_PA, RECORD_SHARE_WITH_QUIET
from hilqual.paths import DEFAULT_CATALOGUE
from hilqual.rig import calibrated_tables
from hilqual.rig.twin import QUIET_VALUES
from hilqual.suite.runner import quiet_run, run_experiment

Z2 = DEFAULT_CATALOGUE / "Z2-pressure-steps-zero-flow.toml"  # the P3 controller at zero flow
GAINS = {"pressure_controller.p3_kp": "N*m/Pa", "pressure_controller.p3_kd": "N*m*s/Pa"}


@pytest.fixture(scope="module")
def tables(rig):
    return calibrated_tables(rig)


@pytest.fixture(scope="module")
def z2():
    return load_experiment(Z2)


def test_the_quiet_twin_is_the_rig_with_its_noise_quantisation_and_ripple_off(rig, tables):
    quiet = TwinAdapter(rig, tables).quiet()
    assert quiet.runs_quiet and quiet._tables is tables  # the record rig's own tables
    for key in QUIET_VALUES:
        section, name = key.split(".")
        if "resolution" in name:
            assert 0 < quiet.parameters[key] < 1e-3 * rig[key]
        else:
            assert quiet.parameters[key] == 0.0
    untouched = [k for k in rig.sources if k not in QUIET_VALUES]
    assert all(quiet.parameters[k] == rig[k] for k in untouched)


def test_the_quiet_rerun_does_not_depend_on_the_seed(rig, tables, z2):
    first = quiet_run(z2, TwinAdapter(rig, tables), seed=0)
    other = quiet_run(z2, TwinAdapter(rig, tables), seed=7)
    np.testing.assert_array_equal(first.trace.to_numpy(), other.trace.to_numpy())
    assert first.health == other.health


def test_noise_and_ripple_are_no_limit_cycle(rig, tables, z2):
    run = run_experiment(z2, TwinAdapter(rig, tables), seed=0)
    assert run.health.passed, run.health.reason
    quiet = {c.signal: c for c in run.health.decay if c.record == "quiet"}
    record = {c.signal: c for c in run.health.decay if c.record == "record"}
    assert quiet["pressure_a_pa"].floor == QUIET_FLOOR_PRESSURE_PA
    np.testing.assert_allclose(record["pressure_a_pa"].floor,
                               RECORD_SHARE_WITH_QUIET * rig["sensors.pressure_full_scale"])
    # the record's noise is far above the quiet run's floor: judged there, it would fail
    assert record["pressure_a_pa"].envelope_last > 5 * QUIET_FLOOR_PRESSURE_PA
    assert quiet["pressure_a_pa"].envelope_last < QUIET_FLOOR_PRESSURE_PA


def test_a_loop_gain_past_its_margin_fails_h1_through_the_quiet_rerun(rig, tables, z2):
    """The pressure loop's gain margin at Z2's operating point (hilqual linearize), exceeded
    by half again: the quiet re-run limit-cycles."""
    scenario = build_scenario(z2, rig)
    document = analysis_document(z2, rig, scenario, at=default_time(z2), tables=tables)
    margin = document["margins"]["pressure_a"]["gain_margin"]
    assert 1.5 < margin < 20  # a loop with a margin to exceed
    raised = rig.with_overrides({key: f"{1.5 * margin * rig[key]} {unit}"
                                 for key, unit in GAINS.items()})
    run = run_experiment(z2, TwinAdapter(raised, tables), seed=0)
    cycles = [p for p in run.health.problems if p.check == "limit_cycle"]
    assert cycles and {p.signal for p in cycles} >= {"pressure_a_pa"}
    assert all("in the quiet re-run" in p.reason for p in cycles)
    quiet = next(c for c in run.health.decay if c.record == "quiet" and c.signal == "pressure_a_pa")
    assert quiet.envelope_last > 100 * QUIET_FLOOR_PRESSURE_PA and not quiet.passed
