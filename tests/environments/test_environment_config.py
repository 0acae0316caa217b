"""Environment descriptions: parameter files, units at the edge, validation, dispatch."""

import math
import re
import tomllib

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hilqual.environments import (
    ENVIRONMENTS,
    MAX_SIGNALS,
    BackhoeBoom,
    InfiniteCylinderFlowToPressure,
    InfiniteCylinderPressureToFlow,
    environment_step,
    make_environment,
)
from hilqual.environments.base import REFERENCE_DIR, parse_kind
from hilqual.units import (
    cylinder_to_per_normalized,
    kg_to_lb as mass_kg_to_lb,
    lb_to_kg as mass_lb_to_kg,
    lbf_to_n,
    per_normalized_to_cylinder,
)

LBF_TO_N = lbf_to_n(1.0)


def parse_quantity(text, kind):
    return parse_kind(text, kind)
from hilqual.errors import InputError

K_D = 0.58 * 0.0254**3 / (2 * math.pi)  # 0.58 in³/rev [m³/rad]
OMEGA_NOM = 3000 * 2 * math.pi / 60
CATALOGUE = "experiments/C2-cylinder-heavy.toml"  # a file name for messages only


def build(name, config=None, file=CATALOGUE):
    return make_environment(name, config, displacement_m3_rad=K_D, nominal_speed_rad_s=OMEGA_NOM,
                            file=file)


# ------------------------------------------------------------------ descriptions

@pytest.mark.parametrize("name, kind, modes", [
    ("infinite_cylinder_flow_to_pressure", 1, ("pressure", "speed")),
    ("infinite_cylinder_pressure_to_flow", 2, ("speed", "speed")),
    ("backhoe_boom", 3, ("speed", "speed")),
])
def test_defaults_build_with_declared_kind_modes_and_signals(name, kind, modes):
    env = build(name)
    assert env.kind == kind and tuple(env.port_modes) == modes
    assert env.port_modes.a == modes[0] and env.port_modes.b == modes[1]
    assert env.out_length == 2 + len(env.signal_names) <= MAX_SIGNALS
    unit_suffix = re.compile(r"^[a-z0-9_]+_(m_s|m_s2|m|pa|rad|rad_s|n|nm|flag)$")
    assert all(unit_suffix.match(s) for s in env.signal_names), env.signal_names
    assert len(set(env.signal_names)) == len(env.signal_names)
    params, state = env.params_array(), env.initial_state()
    assert params.dtype == np.float64 and state.dtype == np.float64
    assert np.all(np.isfinite(params[:-1]))  # the last cylinder slot may be the -inf floor
    assert env.initial_state() is not state  # a fresh copy per run
    assert set(env.sources) == set(env.values)


def test_registry_and_max_signals():
    assert set(ENVIRONMENTS) == {"infinite_cylinder_flow_to_pressure",
                                 "infinite_cylinder_pressure_to_flow", "backhoe_boom"}
    assert MAX_SIGNALS == max(2 + len(c.signal_names) for c in ENVIRONMENTS.values()) == 14


@pytest.mark.parametrize("cls", [InfiniteCylinderFlowToPressure, InfiniteCylinderPressureToFlow,
                                 BackhoeBoom])
def test_every_default_has_value_unit_and_source(cls):
    with open(REFERENCE_DIR / cls.defaults_file, "rb") as handle:
        document = tomllib.load(handle)
    entries = {k: e for section in cls.sections for k, e in document[section].items()}
    assert set(entries) == set(cls.schema.model_fields)  # every key has a default
    for key, entry in entries.items():
        assert entry["source"].strip(), key
        if not isinstance(entry["value"], (int, float)):
            assert re.search(r"[a-zA-Z]", entry["value"]), f"{key} has no unit"


def test_thesis_values_arrive_in_si():
    env = build("infinite_cylinder_flow_to_pressure")
    assert env.values["differentiator_window"] == 10
    area_rod = env.values["area_cap"] / 1.37
    # 600 lbf per normalized rod-motor speed; v_ref = k_d·ω_nom/A_rod ≈ 0.206 m/s
    v_ref = K_D * OMEGA_NOM / area_rod
    # the thesis's 30,000 "lbs" in its model's units: lbf per (normalized speed per second)
    np.testing.assert_allclose(env.values["mass"], 30000 * LBF_TO_N / v_ref, rtol=1e-12)
    pound_mass = build("infinite_cylinder_flow_to_pressure", {"mass": "30000 lb"})
    np.testing.assert_allclose(pound_mass.values["mass"], 30000 * 0.45359237)
    np.testing.assert_allclose(env.values["viscous_friction"], 600 * LBF_TO_N / v_ref, rtol=1e-12)
    np.testing.assert_allclose(env.viscous_friction_per_normalized_n, 600 * LBF_TO_N, rtol=1e-12)


def test_overrides_replace_defaults_and_record_source():
    env = build("infinite_cylinder_pressure_to_flow",
                {"mass": "70000 lb", "viscous_friction": {"value": "-2700 lbf/normalized",
                                                          "source": "thesis p. 77 (C5)"}})
    np.testing.assert_allclose(mass_kg_to_lb(env.values["mass"]), 70000, rtol=1e-12)
    assert env.values["viscous_friction"] < 0  # negative virtual friction allowed (C5)
    assert env.sources["viscous_friction"] == "thesis p. 77 (C5)"
    assert env.sources["mass"] == "catalogue override"
    assert env.wording["mass"] == "70000 lb"


# ------------------------------------------------------------------ units at the edge

@given(st.floats(min_value=1e-3, max_value=1e7))
def test_mass_round_trip(mass_lb):
    np.testing.assert_allclose(mass_kg_to_lb(mass_lb_to_kg(mass_lb)), mass_lb, rtol=1e-14)


@given(st.floats(min_value=-1e5, max_value=1e5), st.floats(min_value=1e-4, max_value=1e-2))
def test_friction_per_normalized_round_trip(friction_lbf, area_rod):
    si = per_normalized_to_cylinder(friction_lbf * LBF_TO_N, area_m2=area_rod,
                                    displacement_m3_rad=K_D, nominal_speed_rad_s=OMEGA_NOM)
    back = cylinder_to_per_normalized(si, area_m2=area_rod, displacement_m3_rad=K_D,
                                      nominal_speed_rad_s=OMEGA_NOM) / LBF_TO_N
    np.testing.assert_allclose(back, friction_lbf, rtol=1e-12, atol=1e-9)


def test_friction_round_trip_through_the_environment():
    env = build("infinite_cylinder_pressure_to_flow", {"viscous_friction": "-2700 lbf/normalized"})
    np.testing.assert_allclose(env.viscous_friction_per_normalized_n / LBF_TO_N, -2700, rtol=1e-12)


@pytest.mark.parametrize("text, kind, si", [
    ("30000 lb", "mass", 13607.7711),
    ("1000 kg*m^2", "inertia", 1000.0),
    ("1000 kg·m²", "inertia", 1000.0),
    ("0.0181 in*lbf*s^2", "inertia", 0.0181 * 0.0254 * LBF_TO_N),
    ("1500 psi", "pressure", 1500 * 6894.757293168),
    ("-0.98 bar", "pressure", -0.98e5),
    ("4.909 in^2", "area", 4.909 * 0.0254**2),
    ("20 deg", "angle", math.radians(20)),
    ("5 mm/s", "velocity", 5e-3),
    ("0.1 lbf/psi", "force_per_pressure", 0.1 * LBF_TO_N / 6894.757293168),
    (1.37, "dimensionless", 1.37),
])
def test_parse_quantity_accepts_units(text, kind, si):
    np.testing.assert_allclose(parse_quantity(text, kind)[0], si, rtol=1e-9)


@pytest.mark.parametrize("text, kind, message", [
    (30000, "mass", "needs a unit"),
    ("30000 m", "mass", r"has dimension \[length\], expected \[mass\]; write e.g. \"30000 lb\""),
    ("heavy", "mass", "cannot parse 'heavy'"),
    (True, "mass", "needs a unit"),
])
def test_parse_quantity_rejects_with_example(text, kind, message):
    with pytest.raises(ValueError, match=message):
        parse_quantity(text, kind)


# ------------------------------------------------------------------ bad input

def test_unknown_key_names_file_and_key():
    with pytest.raises(InputError, match=r"C2-cylinder-heavy\.toml.*key 'mas'.*unknown") as info:
        build("infinite_cylinder_pressure_to_flow", {"mas": "70000 lb"})
    assert info.value.key == "mas" and info.value.file == CATALOGUE


def test_flow_to_pressure_key_is_unknown_to_pressure_to_flow():
    with pytest.raises(InputError, match="key 'differentiator_window'"):
        build("infinite_cylinder_pressure_to_flow", {"differentiator_window": 5})


@pytest.mark.parametrize("name, key, value", [
    ("infinite_cylinder_pressure_to_flow", "mass", "-30000 lb"),
    ("infinite_cylinder_flow_to_pressure", "mass", "0 lb"),
    ("backhoe_boom", "inertia", "-250 kg*m^2"),
    ("backhoe_boom", "boom_mass", "-10 kg"),
    ("backhoe_boom", "area_cap", "0 in^2"),
    ("infinite_cylinder_flow_to_pressure", "differentiator_window", 2.5),
])
def test_negative_or_zero_values_rejected(name, key, value):
    with pytest.raises(InputError, match=rf"C2-cylinder-heavy\.toml, key '{key}': must (be|not be)") as info:
        build(name, {key: value})
    assert info.value.key == key


def test_missing_unit_rejected_by_message():
    with pytest.raises(InputError, match=r"key 'mass': needs a unit, e\.g\. '1\.0 lb'"):
        build("infinite_cylinder_pressure_to_flow", {"mass": 30000})


@pytest.mark.parametrize("angle", ["0.1 rad", "1.5 rad", "90 deg"])
def test_start_angle_outside_limits_rejected(angle):
    with pytest.raises(InputError, match=r"key 'initial_angle': start angle .* outside the limits"):
        build("backhoe_boom", {"initial_angle": angle})


def test_limits_in_wrong_order_rejected():
    with pytest.raises(InputError, match="key 'angle_max': must be above angle_min"):
        build("backhoe_boom", {"angle_max": "0.1 rad", "initial_angle": "0.15 rad",
                               "angle_min": "0.2 rad"})


def test_geometry_where_extension_raises_is_rejected():
    with pytest.raises(InputError, match="extension must lower the boom"):
        build("backhoe_boom", {"base_mount_y": "-0.2 m"})


def test_filter_above_nyquist_rejected():
    with pytest.raises(InputError, match="key 'acceleration_filter_cutoff': must be below"):
        build("infinite_cylinder_flow_to_pressure", {"acceleration_filter_cutoff": "600 Hz"})


def test_unknown_environment_and_bad_rig_values():
    with pytest.raises(InputError, match=r"key 'environment': unknown environment 'boom'"):
        build("boom")
    with pytest.raises(InputError, match="key 'displacement_m3_rad': must be a positive"):
        make_environment("backhoe_boom", displacement_m3_rad=-1.0, nominal_speed_rad_s=OMEGA_NOM)


# ------------------------------------------------------------------ dispatch

@pytest.mark.parametrize("name", sorted(ENVIRONMENTS))
def test_dispatch_equals_direct_step(name):
    env = build(name)
    measured = np.array([2.0e6, 0.5e6, 40.0, -55.0, 5.2])
    params = env.params_array()
    s1, s2 = env.initial_state(), env.initial_state()
    o1, o2 = np.full(MAX_SIGNALS, np.nan), np.full(MAX_SIGNALS, np.nan)
    for _ in range(30):
        env.step(params, s1, measured, o1, 1e-3)
        environment_step(env.kind, params, s2, measured, o2, 1e-3)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(s1, s2)
    assert np.all(np.isfinite(o1[:env.out_length])) and np.all(np.isnan(o1[env.out_length:]))


def test_kind_none_leaves_out_untouched_and_unknown_kind_raises():
    out = np.full(MAX_SIGNALS, 7.0)
    environment_step(0, np.zeros(1), np.zeros(1), np.zeros(5), out, 1e-3)
    np.testing.assert_array_equal(out, 7.0)
    with pytest.raises(ValueError, match="unknown environment kind"):
        environment_step(9, np.zeros(1), np.zeros(1), np.zeros(5), out, 1e-3)
