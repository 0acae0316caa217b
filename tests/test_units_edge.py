"""Units at the edges: parsing with clear errors, and conversions both ways."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hilqual import _quantities, units
from hilqual.errors import InputError

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)

# (to-SI converter, from-SI converter, factor: 1 edge unit in SI)
PAIRS = [
    (units.psi_to_pa, units.pa_to_psi, 6894.757293168361),           # NIST: 1 psi
    (units.gpm_to_m3_s, units.m3_s_to_gpm, 3.785411784e-3 / 60.0),   # US gallon per minute
    (units.lb_to_kg, units.kg_to_lb, 0.45359237),                    # pound-mass, exact
    (units.lbf_to_n, units.n_to_lbf, 4.4482216152605),               # pound-force, exact
    (units.normalized_to_rad_s, units.rad_s_to_normalized, 3000 * 2 * math.pi / 60),
]


@pytest.mark.parametrize("to_si,from_si,factor", PAIRS)
def test_factor(to_si, from_si, factor):
    np.testing.assert_allclose(to_si(1.0), factor, rtol=1e-12)
    np.testing.assert_allclose(from_si(factor), 1.0, rtol=1e-12)


@settings(max_examples=40, deadline=None)
@given(value=finite)
def test_round_trips(value):
    for to_si, from_si, _ in PAIRS:
        np.testing.assert_allclose(from_si(to_si(value)), value, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(units.degc_to_degf(units.degf_to_degc(value)), value,
                               rtol=1e-12, atol=1e-9)


def test_temperatures():
    np.testing.assert_allclose(units.degf_to_degc(110.0), 43.333333, rtol=1e-6)  # R15
    np.testing.assert_allclose(units.degc_to_degf(np.array([0.0, 100.0])), [32.0, 212.0])


def test_thesis_checks():
    # 3000 rpm through 0.58 in^3/rev is 7.53 GPM (Fig. 25 caption)
    k_d = units.parse_quantity("0.58 in^3/rev", "m^3/rad")
    np.testing.assert_allclose(k_d, 1.513e-6, rtol=1e-3)
    np.testing.assert_allclose(units.m3_s_to_gpm(k_d * units.NORMALIZED_SPEED_RAD_S), 7.53,
                               rtol=1e-3)


def test_parse_into_si_and_into_a_unit():
    assert units.parse_quantity("300 psi", "[pressure]") == pytest.approx(2068427.1879505)
    assert units.parse_quantity("0.1 normalized", "rad/s") == pytest.approx(10 * math.pi)
    assert units.parse_quantity("30 degC", "degC") == 30.0
    assert units.parse_quantity("110 degF", "degC") == pytest.approx(43.3333333)
    assert units.parse_quantity("6 gpm", "m^3/s") == pytest.approx(6 * 6.30901964e-5)
    assert units.parse_quantity("6", "dimensionless") == 6.0


def test_friction_per_normalized_speed():
    """'600 lbf/normalized' → N*s/rad → N*s/m for a given piston area and displacement."""
    per_rad = units.parse_quantity("600 lbf/normalized", "N*s/rad")
    np.testing.assert_allclose(per_rad, 600 * 4.4482216152605 / units.NORMALIZED_SPEED_RAD_S)
    area, k_d = 0.005, 1.513e-6
    linear = units.motor_friction_to_cylinder(per_rad, area_m2=area, displacement_m3_rad=k_d)
    np.testing.assert_allclose(linear, per_rad * area / k_d)
    back = units.cylinder_friction_to_motor(linear, area_m2=area, displacement_m3_rad=k_d)
    np.testing.assert_allclose(back, per_rad)


def test_lb_is_mass_lbf_is_force():
    assert units.parse_quantity("30000 lb", "kg") == pytest.approx(13607.7711)
    assert units.parse_quantity("30000 lbs", "kg") == pytest.approx(13607.7711)
    with pytest.raises(InputError, match="'lb' is pound-mass; write 'lbf'"):
        units.parse_quantity("600 lb/normalized", "N*s/rad", file="f.toml", key="friction")


@pytest.mark.parametrize("text,words", [
    ("300", "missing unit"),
    ("300 m", "has dimension"),
    ("three hundred psi", "cannot parse"),
    ("300 bananas", "unknown unit"),
    (True, "expected a quantity string"),
    ("inf psi", "cannot parse"),
])
def test_parse_errors_name_file_key_and_example(text, words):
    with pytest.raises(InputError) as info:
        units.parse_quantity(text, "[pressure]", file="exp.toml", key="ports.b.value")
    message = str(info.value)
    assert message.startswith("exp.toml, key 'ports.b.value': ")
    assert words in message and '"300 psi"' in message


def test_parse_any_quantity():
    value, dimension = units.parse_any_quantity("250 kg*m^2")
    assert value == 250.0 and dimension == units.parse_any_quantity("1 m^2*g")[1]
    assert dimension != units.parse_any_quantity("1 m*kg")[1]
    assert units.parse_any_quantity(1.37) == (1.37, "dimensionless")
    with pytest.raises(ValueError, match="unknown unit"):
        units.parse_any_quantity("3 foo")


def test_registry_is_private():
    import pint

    assert pint.get_application_registry().get() is not units.ureg
    assert "normalized" not in dir(pint.get_application_registry().get())


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(min_value=-1e12, max_value=1e12, allow_nan=False), min_size=1,
                max_size=20),
       st.sampled_from([("Pa", "psi"), ("psi", "Pa"), ("rad/s", "normalized"),
                        ("m^3/s", "gpm"), ("rad/s", "rpm"), ("m^3/rad", "in^3/rev"),
                        ("degC", "degF"), ("degF", "K"), ("N*m", "lbf*ft")]))
def test_convert_is_pints_own_result_to_the_bit(values, pair):
    """A multiplicative conversion is one product by pint's factor, an offset one goes
    through pint: either way the very numbers pint gives, for arrays and for floats."""
    source, target = pair
    expected = units.ureg.Quantity(np.asarray(values), source).m_as(target)
    np.testing.assert_array_equal(units.convert(values, source, target), expected)
    for value, one in zip(values, expected):
        assert units.convert(value, source, target) == float(one)


def test_remembered_parse_tells_number_types_apart():
    """The same text twice gives the same answer; 1, 1.0 and True are different inputs."""
    assert units.quantity_problem("300 psi", "[pressure]") == \
        units.quantity_problem("300 psi", "[pressure]")
    assert units.quantity_problem(1, "dimensionless") == (1.0, None)
    assert units.quantity_problem(True, "dimensionless")[0] is None
    assert units.quantity_problem(1.0, "dimensionless") == (1.0, None)
    with pytest.raises(InputError, match="missing unit"):
        units.parse_quantity("3", "s", file="f.toml", key="k")


@settings(max_examples=80, deadline=None)
@given(st.floats(min_value=-1e12, max_value=1e12, allow_nan=False),
       st.sampled_from([("Pa", "[pressure]"), ("psi", "[pressure]"), ("psi", "Pa"),
                        ("m^3", "m^3"), ("in^3", "m^3"), ("N*m*s/rad", "N*m*s/rad"),
                        ("lbf*in*s^2", "[force]*[length]*[time]^2"), ("kg*m^2", "kg*m^2"),
                        ("gpm", "[volume]/[time]"), ("normalized", "rad/s"),
                        ("degC", "degC"), ("degF", "degC"), ("degC", "[temperature]"),
                        ("dimensionless", "dimensionless"), ("", "dimensionless"),
                        ("%", "dimensionless"), ("lb", "[force]"), ("furlong", "m")]))
def test_a_new_number_is_the_answer_pint_gives_its_text(value, pair):
    """A number in a unit of a plain factor is answered as number x factor; any text, so
    answered or not, gets pint's own answer (value or problem) to the bit."""
    unit, target = pair
    text = f"{value!r} {unit}".strip()
    assert units.quantity_problem(text, target) == _quantities._parse(text, target)
    answer = _quantities._product(text, target)
    assert answer is None or answer == _quantities._parse(text, target)


def test_only_texts_of_offset_or_unknown_units_are_answered_alone():
    """``30 degC`` in degC and ``2.5e9 Pa`` in SI are products of a factor asked once; ``86
    degF`` in degC is answered by pint as a whole (what a sweep's workers would each need
    pint's registry for)."""
    before = units.texts_answered_alone()
    assert units.quantity_problem("31.25 degC", "degC") == (31.25, None)
    assert units.quantity_problem("2512345678.5 Pa", "[pressure]") == (2512345678.5, None)
    assert units.texts_answered_alone() == before
    assert units.quantity_problem("86.123 degF", "degC")[0] == pytest.approx(30.0683333)
    assert units.texts_answered_alone() == before + 1


@settings(max_examples=60, deadline=None)
@given(st.floats(min_value=-1e9, max_value=1e9, allow_nan=False),
       st.sampled_from([("lbf/normalized", "N/normalized"), ("lbf*s/normalized", "N*s/normalized"),
                        ("N*s/normalized", "N*s/normalized"), ("kN/normalized", "N/normalized")]))
def test_magnitude_in_is_pints_expression_to_the_bit(value, pair):
    """A number in a unit of a plain factor is what pint's expression parser gives the text."""
    unit, target = pair
    text = f"{value!r} {unit}"
    assert units.magnitude_in(text, target) == units.ureg.Quantity(text).m_as(target)


@pytest.mark.parametrize("text, target", [
    ("30000 lb", "[force]"), ("3 m", "[time]"), ("2 lbs", "[force]"), ("5 psi", "s"),
    ("1 kg*m^2", "[force]*[time]^2"), ("3", "s"), ("1e999 Pa", "[pressure]"),
])
def test_a_problem_from_the_unit_alone_is_pints_own(text, target):
    """A unit of the wrong dimension is answered from the unit (no question about the text),
    with :func:`_parse`'s very message; a missing unit or an infinite value by _parse."""
    assert units.quantity_problem(text, target) == _quantities._parse(text, target)
    assert units.quantity_problem(text, target)[1] is not None
