"""Sensitivities of the motor-hose mode to the rig's parameters."""

import math

import numpy as np
import pytest
from analysis_helpers import linear_scenario

from hilqual.analysis.sensitivity import EXCLUDED, rig_parameter_keys, sensitivities
from hilqual.rig import RIG_SCHEMA

AT_S = 0.3  # [s]


@pytest.fixture(scope="module")
def linear_sensitivities(linear_rig, linear_tables):
    keys = ["hose.bulk_modulus", "hose.volume", "gear_motor.leakage_coefficient", "supply.moog_damping"]
    found = sensitivities(linear_rig, linear_scenario(linear_rig), AT_S, tables=linear_tables, keys=keys,
                          samples=2, window_s=0.01)
    return {s.parameter: s for s in found if s.port == "a"}


def test_bulk_modulus_and_volume_act_as_their_ratio(linear_sensitivities):
    """(V/beta) p' = ...: beta and V enter only as beta/V, so their effects are opposite
    (rtol 1e-6: the same models up to rounding)."""
    beta, volume = linear_sensitivities["hose.bulk_modulus"], linear_sensitivities["hose.volume"]
    np.testing.assert_allclose(beta.d_damping_d_log, -volume.d_damping_d_log, rtol=1e-6)
    np.testing.assert_allclose(beta.d_frequency_hz_d_log, -volume.d_frequency_hz_d_log, rtol=1e-6)


def test_frequency_grows_as_the_root_of_the_bulk_modulus(linear_rig, linear_sensitivities):
    """f ~ sqrt(beta k_d^2 / (V J)): d f / d ln beta = f / 2 (2 %: the +-5 % central difference
    of a square root, and the leakage's small share of the stiffness)."""
    s = linear_sensitivities["hose.bulk_modulus"]
    np.testing.assert_allclose(s.d_frequency_hz_d_log, s.nominal_frequency_hz / 2, rtol=0.02)
    assert s.similarity > 0.999


def test_leakage_damps_the_mode_and_a_parameter_of_an_unused_part_does_nothing(linear_sensitivities):
    """Leakage is the linear rig's main damping (c beta / V >> b / J); the supply is off, so
    the Moog valve's damping cannot act (exactly 0: the same models)."""
    assert linear_sensitivities["gear_motor.leakage_coefficient"].d_damping_d_log > 0.0
    assert linear_sensitivities["supply.moog_damping"].d_damping_d_log == 0.0


def test_the_ranking_is_by_the_size_of_the_damping_effect(linear_rig, linear_tables):
    found = sensitivities(linear_rig, linear_scenario(linear_rig), AT_S, tables=linear_tables, samples=1,
                          keys=["hose.volume", "supply.moog_damping", "gear_motor.leakage_coefficient"])
    sizes = [abs(s.d_damping_d_log) for s in found]
    assert sizes == sorted(sizes, reverse=True)


def test_every_numeric_rig_parameter_is_perturbed_or_excluded_with_a_reason(rig):
    keys = set(rig_parameter_keys(rig))
    for section, specs in RIG_SCHEMA.items():
        for key in specs:
            dotted = f"{section}.{key}"
            assert dotted in keys or dotted in EXCLUDED or rig[dotted] == 0.0
    assert all(isinstance(reason, str) and reason for reason in EXCLUDED.values())


def test_a_parameter_at_the_edge_of_its_range_is_differenced_one_sided(linear_rig, linear_tables):
    """speed_controller.leakage_compensation = 1 may not exceed 1: one-sided difference."""
    found = sensitivities(linear_rig, linear_scenario(linear_rig), AT_S, tables=linear_tables, samples=1,
                          keys=["speed_controller.leakage_compensation"])
    assert found and all(s.one_sided for s in found)
    assert all(math.isfinite(s.d_damping_d_log) for s in found)
