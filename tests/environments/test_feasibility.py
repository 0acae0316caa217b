"""Closed-form emulation figures (hilqual.environments.feasibility) against models that ring."""

import math

import numpy as np
import pytest

from hilqual.environments.backhoe import backhoe_boom_step
from hilqual.environments.cylinder import pressure_to_flow_step
from hilqual.environments.dispatch import make_environment_on_rig
from hilqual.environments.feasibility import (
    emulation_figures,
    hose_capacitance_m3_pa,
    motor_hose_frequency_hz,
    unit_inertia_kg_m2,
)

DT = 1e-3


def build(rig, name, **config):
    return make_environment_on_rig(name, config, rig)


def ring_frequency(step, env, rig, pressures, kick_index, kick, steps=4000):
    """Run an environment's step on two closed ideal hoses of the rig (dp/dt = -k_d·ω/C_h,
    motors tracking exactly) after a small velocity kick; frequency from zero crossings."""
    params, state = env.params_array(), env.initial_state()
    state[kick_index] = kick
    c_h, k_d = hose_capacitance_m3_pa(rig), rig["gear_motor.displacement"]
    p, out, speeds = np.array(pressures, float), np.zeros(env.out_length), []
    for _ in range(steps):
        step(params, state, np.array([p[0], p[1], 0.0, 0.0, 6.0]), out, DT)
        p -= DT * k_d * out[:2] / c_h
        speeds.append(out[0])
    crossings = np.flatnonzero(np.diff(np.sign(speeds)) != 0)
    return (len(crossings) - 1) / (2 * DT * (crossings[-1] - crossings[0]))


def test_unit_figures_of_the_thesis_rig(rig):
    """R1-R2: 9.9e-3 + 2.05e-3 + 35e-6 kg·m²; the shaft on its hose rings near 6 Hz, the
    thesis's pressure bandwidth with flow (P4)."""
    assert unit_inertia_kg_m2(rig) == pytest.approx(0.01198, rel=1e-3)
    assert hose_capacitance_m3_pa(rig) == pytest.approx(1.2e-4 / 0.9e9, rel=1e-12)
    k_d = rig["gear_motor.displacement"]
    expected = k_d / math.sqrt(unit_inertia_kg_m2(rig) * hose_capacitance_m3_pa(rig)) / (2 * math.pi)
    assert motor_hose_frequency_hz(rig) == pytest.approx(expected, rel=1e-12)
    assert 5.0 < motor_hose_frequency_hz(rig) < 7.0


@pytest.mark.parametrize("inertia", ["1000 kg*m^2", "250 kg*m^2", "100 kg*m^2"])
def test_backhoe_oil_column_frequency_is_what_the_model_rings_at(rig, inertia):
    env = build(rig, "backhoe_boom", inertia=inertia, coulomb_friction="0 N",
                pressure_friction="0 N/MPa", viscous_friction="0 N*s/m")
    figures = emulation_figures(env, rig)
    holding = env.holding_pressure_rod_pa(env.values["initial_angle"])
    measured = ring_frequency(backhoe_boom_step, env, rig, [holding, 0.0], 1, 0.01)
    assert measured == pytest.approx(figures["oil_column_frequency_hz"], rel=0.02)
    arm = figures["moment_arm_m"]
    k_d, area_cap = rig["gear_motor.displacement"], env.values["area_cap"]
    assert figures["reflected_inertia_kg_m2"] == pytest.approx(
        env.values["inertia"] * (k_d / (area_cap * arm)) ** 2, rel=1e-12)


def test_backhoe_figures_at_a_given_moment_arm(rig):
    env = build(rig, "backhoe_boom", inertia="250 kg*m^2")
    near, far = (emulation_figures(env, rig, moment_arm_m=r) for r in (0.1, 0.2))
    assert far["oil_column_frequency_hz"] == pytest.approx(2 * near["oil_column_frequency_hz"])
    assert near["reflected_inertia_kg_m2"] == pytest.approx(4 * far["reflected_inertia_kg_m2"])


def test_pressure_to_flow_oil_column_frequency_is_what_the_model_rings_at(rig):
    env = build(rig, "infinite_cylinder_pressure_to_flow", mass="1000 lbf*s/normalized",
                viscous_friction="0 lbf/normalized")
    figures = emulation_figures(env, rig)
    measured = ring_frequency(pressure_to_flow_step, env, rig, [1.0e6, 1.0e6 / 1.37], 0, 1e-3)
    assert measured == pytest.approx(figures["oil_column_frequency_hz"], rel=0.02)
    assert "loop_gain_ratio" not in figures


def test_flow_to_pressure_loop_gain_scales_with_the_mass(rig):
    light = emulation_figures(build(rig, "infinite_cylinder_flow_to_pressure",
                                    mass="3000 lbf*s/normalized"), rig)
    heavy = emulation_figures(build(rig, "infinite_cylinder_flow_to_pressure"), rig)
    assert heavy["loop_gain_ratio"] == pytest.approx(10 * light["loop_gain_ratio"], rel=1e-12)
    assert heavy["loop_gain_ratio"] == pytest.approx(23.2, rel=0.01)
    assert "oil_column_frequency_hz" not in heavy
