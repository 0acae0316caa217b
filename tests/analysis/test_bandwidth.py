"""The linear model's -90 deg bandwidths against the chirps measured on the nonlinear twin."""

import pytest
from analysis_helpers import catalogue_scenario

from hilqual.analysis.ensemble import averaged_bandwidth_90deg_hz, window_models
from hilqual.analysis.summary import chirp_bandwidth_specs, default_time
from hilqual.qualify.measure import measure
from hilqual.qualify.rigview import twin_view
from hilqual.rig import simulate


@pytest.mark.parametrize("experiment_id", ["S1", "P4"])
def test_linear_bandwidth_is_within_10_percent_of_the_chirp(rig, experiment_id):
    """The chirp's H1 estimate (the suite's own metric on the twin's trace) and the response
    of the models at 8 instants of the 0.1 s before the chirp starts, averaged.  10 %: the
    agreement the linear analysis is held to; the chirp also sees the 50 psi / 0.03
    normalized amplitude and the operating point moving over 12 s (measured: S1 0.1 %,
    P4 1.7 %)."""
    experiment, scenario = catalogue_scenario(experiment_id, rig)
    name, input_column, output_column = chirp_bandwidth_specs(experiment)[0]
    measured = measure(experiment, simulate(rig, scenario, seed=experiment.seed), twin_view(rig))[name].value
    window = window_models(rig, scenario, default_time(experiment), seed=experiment.seed)
    linear = averaged_bandwidth_90deg_hz(window.models, input_column, output_column)
    assert abs(linear - measured) / measured < 0.10
