"""The ch. VI sizing equations (hilqual.sizing.equations): thesis known answers, the closed-form
optimum against a numerical minimiser, and the properties the module docstring claims."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from hilqual.environments.feasibility import unit_inertia_kg_m2
from hilqual.rig import load_rig
from hilqual.sizing import equations as eq
from hilqual.units import convert, gpm_to_m3_s, psi_to_pa

THESIS_KD = convert(0.58, "in^3/rev", "m^3/rad")  # appendix p. 101 [m³/rad]
RPM = 60.0 / (2.0 * math.pi)

positive = st.floats(min_value=1e-3, max_value=1e3, allow_nan=False, allow_infinity=False)


def test_thesis_torque_from_pressure():
    """Ch. VI: 1700 psi on 0.58 in³/rev is 17.7 N·m (the rig's 19.5 N·m motor
    holds it, which is why the appendix gives 1200-1700 psi)."""
    torque = eq.torque_from_pressure_nm(psi_to_pa(1700.0), THESIS_KD)
    np.testing.assert_allclose(torque, 17.7, atol=0.05)  # 17.73: the thesis rounds to 17.7


def test_thesis_speed_from_flow():
    """7.5 GPM through 0.58 in³/rev is about 2990 rpm (appendix: '7.5 GPM ~ 3000 rpms')."""
    speed = eq.speed_from_flow_rad_s(gpm_to_m3_s(7.5), THESIS_KD)
    np.testing.assert_allclose(speed * RPM, 2990.0, atol=5.0)  # 2987 rpm, 'about 2990'


def test_shaft_inertia_of_the_thesis_rig_is_the_rig_model_s():
    rig = load_rig()
    inertia = eq.shaft_inertia_kg_m2(rig["motor.rotor_inertia"], rig["motor.coupling_inertia"],
                                     rig["gear_motor.inertia"])
    np.testing.assert_allclose(inertia, unit_inertia_kg_m2(rig), rtol=1e-15)
    np.testing.assert_allclose(inertia, 0.01198, rtol=1e-3)  # 9.9e-3 + 2.05e-3 + 35e-6


def test_torque_from_flow_rate_known_answer():
    """(J q̇ + b q)/k_d with round numbers: (0.01·2e-3 + 1e-3·1e-4)/1e-6 = 20.1 N·m."""
    np.testing.assert_allclose(eq.torque_from_flow_rate_nm(2e-3, 1e-4, 0.01, 1e-3, 1e-6), 20.1,
                               rtol=1e-12)
    np.testing.assert_allclose(eq.acceleration_from_flow_rate_rad_s2(2e-3, 1e-6), 2000.0)


def test_scaled_gear_motor_inertia_passes_through_the_reference():
    np.testing.assert_allclose(eq.scaled_gear_motor_inertia_kg_m2(THESIS_KD, THESIS_KD, 35e-6),
                               35e-6, rtol=1e-15)
    np.testing.assert_allclose(eq.scaled_gear_motor_inertia_kg_m2(2 * THESIS_KD, THESIS_KD, 35e-6),
                               70e-6, rtol=1e-15)


def _numerical_optimum(p, q, qdot, fixed, b, j):
    """Minimise the required torque with the gear motor's inertia j·k on the shaft."""
    def torque(log_k):
        k = math.exp(log_k)
        return eq.required_torque_nm(p, q, qdot, fixed + j * k, b, k)

    guess = math.log(math.sqrt((fixed * qdot + b * q) / p))
    found = minimize_scalar(torque, bracket=(guess - 3, guess + 3), tol=1e-12)
    return math.exp(found.x), found.fun


def test_thesis_rig_optimum_against_a_numerical_minimiser():
    """The thesis rig at 1700 psi, 7.5 GPM and 20 GPM/s: closed form = Brent's minimum."""
    p, q, qdot = psi_to_pa(1700.0), gpm_to_m3_s(7.5), gpm_to_m3_s(20.0)
    fixed, b, j = 9.9e-3 + 2.045e-3, 5e-4, 35e-6 / THESIS_KD
    k_opt = eq.optimal_displacement_m3_rad(p, q, qdot, fixed, b)
    k_num, t_num = _numerical_optimum(p, q, qdot, fixed, b, j)
    # Brent in log k to 1e-12: the flat minimum pins k to ~1e-6 relative, T to ~1e-12
    np.testing.assert_allclose(k_opt, k_num, rtol=1e-5)
    np.testing.assert_allclose(eq.minimum_required_torque_nm(p, q, qdot, fixed, b, j), t_num,
                               rtol=1e-10)
    # and the thesis's 0.58 in³/rev is above it: ~0.44 in³/rev would need less torque
    assert convert(k_opt, "m^3/rad", "in^3/rev") < 0.58


@settings(max_examples=60, deadline=None)
@given(p=positive, q=positive, qdot=positive, fixed=positive, b=positive,
       j=st.floats(min_value=0.0, max_value=1e3))
def test_optimum_closed_form_is_the_minimum(p, q, qdot, fixed, b, j):
    """For any positive inputs the closed form matches the numerical minimum, and no other
    displacement needs less torque (scaled to O(1) numbers: the formula is scale-free)."""
    k_opt = eq.optimal_displacement_m3_rad(p, q, qdot, fixed, b)
    t_opt = eq.minimum_required_torque_nm(p, q, qdot, fixed, b, j)
    np.testing.assert_allclose(t_opt, eq.required_torque_nm(p, q, qdot, fixed + j * k_opt, b, k_opt),
                               rtol=1e-12)
    k_num, t_num = _numerical_optimum(p, q, qdot, fixed, b, j)
    np.testing.assert_allclose(k_opt, k_num, rtol=1e-4)  # flat minimum: k to ~sqrt(tol)
    np.testing.assert_allclose(t_opt, t_num, rtol=1e-9)
    for factor in (0.5, 0.9, 1.1, 2.0):
        k = factor * k_opt
        assert eq.required_torque_nm(p, q, qdot, fixed + j * k, b, k) >= t_opt * (1 - 1e-12)


@settings(max_examples=60, deadline=None)
@given(p=positive, q=positive, qdot=positive, fixed=positive, b=positive)
def test_optimum_is_where_the_falling_and_rising_terms_are_equal(p, q, qdot, fixed, b):
    """p·k* = (J_0 q̇ + b q)/k*: so the larger-of-the-two combination has the same optimum."""
    k = eq.optimal_displacement_m3_rad(p, q, qdot, fixed, b)
    np.testing.assert_allclose(eq.torque_from_pressure_nm(p, k),
                               eq.torque_from_flow_rate_nm(qdot, q, fixed, b, k), rtol=1e-12)


def test_no_dynamic_requirement_gives_zero_displacement():
    assert eq.optimal_displacement_m3_rad(1e7, 1e-4, 0.0, 0.01, 0.0) == 0.0


def test_bandwidth_of_a_sampled_flow_sine():
    """A 3 Hz sine of 1e-4 m³/s: its steepest sampled slope gives back 3 Hz."""
    t = np.arange(0.0, 2.0, 1e-4)
    q = 1e-4 * np.sin(2 * np.pi * 3.0 * t)
    qdot_max = np.max(np.abs(np.diff(q))) / 1e-4
    # the backward difference at 1e-4 s under-reads the peak slope by (2π f dt)²/24 ≈ 1e-6
    np.testing.assert_allclose(eq.bandwidth_from_flow_rate_hz(qdot_max, 1e-4), 3.0, rtol=1e-5)


def test_required_bandwidth_takes_the_natural_frequency_when_higher():
    assert eq.required_bandwidth_hz(2 * np.pi * 1e-4, 1e-4) == pytest.approx(1.0, rel=1e-12)
    assert eq.required_bandwidth_hz(2 * np.pi * 1e-4, 1e-4, natural_frequency_hz=4.7) == 4.7
    assert eq.required_bandwidth_hz(2 * np.pi * 1e-4, 1e-4, natural_frequency_hz=0.5) == \
        pytest.approx(1.0, rel=1e-12)


@settings(max_examples=80, deadline=None)
@given(torque=positive, p=positive, q=positive, qdot=positive, inertia=positive, b=positive,
       k=positive, natural=st.one_of(st.none(), positive))
def test_torque_limited_bandwidth_is_the_torque_check(torque, p, q, qdot, inertia, b, k, natural):
    """f_T ≥ f_req exactly when the torque suffices (module docstring), up to rounding."""
    f_req = eq.required_bandwidth_hz(qdot, q, natural)
    amplitude = min(q, qdot / (2 * np.pi * f_req))
    f_t = eq.torque_limited_bandwidth_hz(torque, p, q, amplitude, inertia, b, k)
    needed = eq.required_torque_nm(p, q, qdot, inertia, b, k)
    if abs(needed - torque) > 1e-9 * torque:  # away from the tie, the two checks agree
        assert (f_t >= f_req) == (torque >= needed)


def test_torque_limited_bandwidth_edges():
    assert eq.torque_limited_bandwidth_hz(1.0, 1e7, 1e-4, 1e-4, 0.01, 0.0, 1e-6) == 0.0  # 10 N·m > 1
    assert eq.torque_limited_bandwidth_hz(20.0, 1e7, 0.0, 0.0, 0.01, 0.0, 1e-6) == math.inf


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), inertia=positive, b=positive, k=positive)
def test_torque_along_a_trace_never_exceeds_the_worst_case(seed, inertia, b, k):
    """|k_d p − (J q̇ + b q)/k_d| ≤ p_max k_d + (J q̇_max + b q_max)/k_d for any trace."""
    rng = np.random.default_rng(seed)
    p, q, qdot = rng.normal(size=(3, 50)) * rng.uniform(0.1, 10.0, size=(3, 1))
    history = eq.shaft_torque_history_nm(p, q, qdot, inertia, b, k)
    bound = eq.required_torque_nm(np.max(np.abs(p)), np.max(np.abs(q)), np.max(np.abs(qdot)),
                                  inertia, b, k)
    assert np.max(np.abs(history)) <= bound * (1 + 1e-12)
