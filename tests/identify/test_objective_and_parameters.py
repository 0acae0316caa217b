"""The objective's distances in band widths, and the unit cube of the declared scales."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hilqual.catalogue.loader import load_experiment
from hilqual.errors import InputError
from hilqual.identify.objective import PENALTY, distance, reading
from hilqual.identify.parameters import environment_overrides, resolve_parameters
from hilqual.identify.spec import parse_identify_spec
from hilqual.qualify.criteria import (AtLeast, AtMost, Between, GreaterThanReference,
                                      Trend, evaluate, evaluate_trend)
from hilqual.rig import load_rig

from identify_helpers import CATALOGUE


def _verdict(band, value, reference=None):
    return evaluate(band, value, figure="S1", metric="x_hz", reference_value=reference)


@pytest.mark.parametrize("band, value, expected", [
    (Between(1.0, 3.0), 2.0, 0.0),              # inside: zero
    (Between(1.0, 3.0), 4.0, 0.5),              # 1 above a band 2 wide: half a width
    (Between(1.0, 3.0), 0.0, 0.5),
    (AtLeast(10.0), 8.0, 0.2),                  # one-sided: width = |threshold| = 10
    (AtMost(5.0), 6.0, 0.2),
    (AtMost(0.0), 3.0, 3.0),                    # threshold 0: width 1 in the metric's unit
    (AtLeast(-4.0), -6.0, 0.5),                 # |threshold| of a negative threshold
])
def test_distance_known_answers(band, value, expected):
    np.testing.assert_allclose(distance(band, _verdict(band, value)), expected, rtol=1e-12)


def test_reference_band_distance_in_widths_of_the_threshold():
    band = GreaterThanReference("P4:bandwidth_90deg_hz", 1.5)   # > 1.5 x 4 = 6
    verdict = _verdict(band, 4.5, reference=4.0)
    np.testing.assert_allclose(distance(band, verdict), 0.25, rtol=1e-12)  # (6 - 4.5) / 6
    values, offset, width = reading(band, verdict)
    assert values == [4.5] and offset == pytest.approx(6.0) and width == pytest.approx(6.0)


def test_trend_distance_is_the_worst_step_over_the_largest_value():
    band = Trend("decreasing", "environment.inertia")
    verdict = evaluate_trend(band, [1.0, 2.0, 3.0], [5.0, 6.0, 4.0], figure="B6", metric="f_hz")
    np.testing.assert_allclose(distance(band, verdict), 1.0 / 6.0, rtol=1e-12)


def test_errors_cost_the_penalty():
    band = Between(1.0, 3.0)
    assert distance(band, _verdict(band, math.nan)) == PENALTY
    assert reading(band, _verdict(band, math.nan))[0] is None


@given(low=st.floats(-1e3, 1e3), width=st.floats(1e-3, 1e3), x=st.floats(-1e4, 1e4))
def test_distance_is_zero_exactly_inside_and_grows_outside(low, width, x):
    band = Between(low, low + width)
    d = distance(band, _verdict(band, x))
    assert d >= 0.0
    assert (d == 0.0) == (low <= x <= low + width)
    if x > low + width:
        farther = distance(band, _verdict(band, x + width))
        np.testing.assert_allclose(farther - d, 1.0, rtol=1e-6, atol=1e-9)  # one width more


def _spec(parameters: dict):
    return parse_identify_spec({"training": ["S3"], "budget": 10, "parameters": parameters},
                               file="spec.toml")


def test_log_scale_centre_is_the_geometric_mean(rig):
    (p,) = resolve_parameters(_spec({"rig.hose.bulk_modulus": {}}), rig)
    np.testing.assert_allclose(p.from_unit(0.5), math.sqrt(0.4e9 * 1.4e9), rtol=1e-12)
    np.testing.assert_allclose([p.from_unit(0.0), p.from_unit(1.0)], [0.4e9, 1.4e9], rtol=1e-12)
    assert p.text(9e8) == "900000000.0 Pa" and p.prior == 9e8


@given(z=st.floats(0.0, 1.0))
def test_unit_cube_round_trip(z):
    rig = load_rig()
    for key in ("rig.hose.bulk_modulus", "rig.gear_motor.breakaway_ratio"):
        (p,) = resolve_parameters(_spec({key: {}}), rig)
        np.testing.assert_allclose(p.to_unit(p.from_unit(z)), z, atol=1e-12)


def test_narrower_bounds_are_taken(rig):
    (p,) = resolve_parameters(_spec({"rig.hose.bulk_modulus": {"low": "0.5e9 Pa",
                                                                "high": "1000 MPa"}}), rig)
    np.testing.assert_allclose([p.low, p.high], [0.5e9, 1.0e9], rtol=1e-12)


@pytest.mark.parametrize("parameters, problem", [
    ({"rig.hose.colour": {}}, "unknown parameter"),
    ({"rig.motor.rotor_inertia": {}}, "not declared uncertain"),
    ({"rig.hose.bulk_modulus": {"low": "0.3e9 Pa"}}, "bounds outside the declared range"),
    ({"rig.hose.bulk_modulus": {"high": "2e9 Pa"}}, "bounds outside the declared range"),
    ({"rig.hose.bulk_modulus": {"low": "0.5 m"}}, "dimension"),
    ({"environment.backhoe_4410.inertia": {}}, "not declared uncertain"),
    ({"environment.backhoe_4410.colour": {}}, "unknown parameter"),
    ({"environment.garden.mass": {}}, "unknown environment file"),
])
def test_bad_parameters_name_the_key(rig, parameters, problem):
    with pytest.raises(InputError, match=problem) as raised:
        resolve_parameters(_spec(parameters), rig)
    assert raised.value.key == f"parameters.{next(iter(parameters))}"
    assert raised.value.file == "spec.toml"


def test_environment_values_reach_only_experiments_that_do_not_set_them(rig):
    spec = _spec({"environment.backhoe_4410.viscous_friction": {},
                  "environment.backhoe_4410.coulomb_friction": {}})
    friction, coulomb = resolve_parameters(spec, rig)
    by_file = {"backhoe_4410": {"viscous_friction": friction.text(3e4),
                                "coulomb_friction": coulomb.text(400.0)}}
    b1 = load_experiment(CATALOGUE / "B1-boom-lowering.toml")
    b6 = load_experiment(CATALOGUE / "B6-boom-stop-inertia.toml")   # sets its own friction
    c3 = load_experiment(CATALOGUE / "C3-pressure-to-flow-30000lb.toml")
    s3 = load_experiment(CATALOGUE / "S3-speed-step.toml")
    assert environment_overrides(b1, by_file) == {"environment.viscous_friction": "30000.0 N*s/m",
                                                  "environment.coulomb_friction": "400.0 N"}
    assert "environment.viscous_friction" not in environment_overrides(b6, by_file)
    assert environment_overrides(c3, by_file) == {} and environment_overrides(s3, by_file) == {}
