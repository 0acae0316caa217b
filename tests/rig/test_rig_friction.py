"""The motor pair's friction (physics.friction_levels): dissipation, the Stribeck curve, and
why its slope matters at the speed a shaft creeps at to hold pressure.

A shaft that holds pressure at zero flow or valve neutral turns slowly to pump back its own
leakage, ``w = c p / k_d`` (0.2-1 rad/s over 300-1600 psi on the thesis rig).  There the falling
Stribeck curve is a negative viscous damper of slope ``dF/dw``; docs/ENVIRONMENTS.md §5 gives
the linear analysis that found it.
"""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hilqual.rig.physics import friction_levels
from hilqual.units import psi_to_pa

KD = 1.513e-6  # [m^3/rad] 0.58 in^3/rev (thesis appendix p. 101)


def _slope(pressure, speed, rig, dw=1e-6):
    """d(kinetic friction)/d(speed) [N*m*s/rad] by central differences."""
    gm = rig.section("gear_motor")
    args = (pressure, gm["displacement"], gm["coulomb_torque"], gm["pressure_friction"],
            gm["breakaway_ratio"], gm["stribeck_speed"])
    up, _ = friction_levels(*args, speed + dw)
    down, _ = friction_levels(*args, speed - dw)
    return (up - down) / (2.0 * dw)


@settings(max_examples=60, deadline=None)
@given(pressure=st.floats(-1e5, 2.5e7), speed=st.floats(-400.0, 400.0),
       coulomb=st.floats(0.0, 1.0), share=st.floats(0.0, 0.1), breakaway=st.floats(1.0, 4.0),
       stribeck=st.floats(0.5, 20.0))
def test_friction_dissipates_and_lies_between_coulomb_and_breakaway(pressure, speed, coulomb, share,
                                                                     breakaway, stribeck):
    """Kinetic friction is never negative (it opposes the motion, so its power -F|w| <= 0),
    is at least the Coulomb level and at most the breakaway level, and never exceeds at a
    higher speed what it is at a lower one (the Stribeck curve only falls)."""
    kinetic, static = friction_levels(pressure, KD, coulomb, share, breakaway, stribeck, speed)
    coulomb_level = coulomb + share * KD * abs(pressure)
    assert kinetic >= 0.0 and -kinetic * abs(speed) <= 0.0
    assert coulomb_level - 1e-12 <= kinetic <= static + 1e-12
    faster, _ = friction_levels(pressure, KD, coulomb, share, breakaway, stribeck, 1.1 * speed + math.copysign(0.1, speed))
    assert faster <= kinetic + 1e-12


def test_stribeck_slope_has_its_known_extreme():
    """Steepest fall of F(w) = Fc + (Fs - Fc) exp(-(w/ws)^2) is at w = ws/sqrt(2):
    dF/dw = -(Fs - Fc) sqrt(2) exp(-1/2) / ws (differentiate twice)."""
    fc, ratio, ws = 0.5, 2.5, 5.0
    w = np.linspace(0.01, 20.0, 4001)
    f = np.array([friction_levels(0.0, KD, fc, 0.0, ratio, ws, x)[0] for x in w])
    slope = np.gradient(f, w)
    expected = -(ratio - 1.0) * fc * math.sqrt(2.0) * math.exp(-0.5) / ws
    np.testing.assert_allclose(slope.min(), expected, rtol=1e-4)  # grid step 5 mm/s, 2nd-order differences
    np.testing.assert_allclose(w[np.argmin(slope)], ws / math.sqrt(2.0), atol=0.01)


def test_creep_speed_sits_below_the_steepest_stribeck_slope(rig):
    """The rig's Stribeck speed puts the steepest falling slope (at ws/sqrt(2)) above the creep
    speed of a shaft holding up to 1600 psi at zero flow, so the negative damping there is
    less than the curve's extreme (by the factor sqrt(2) x exp(-x^2 + 1/2), x = creep/ws); at
    B1's 600 psi hold it is -0.026 N*m*s/rad (-0.072 with the former ws = 3 rad/s)."""
    c, kd = rig["gear_motor.leakage_coefficient"], rig["gear_motor.displacement"]
    gm = rig.section("gear_motor")
    ws = gm["stribeck_speed"]
    for pressure_psi in (300.0, 600.0, 1000.0, 1600.0):
        p = psi_to_pa(pressure_psi)
        creep = c * p / kd  # [rad/s] the speed that pumps back the leakage
        assert creep < ws / math.sqrt(2.0)
        coulomb = gm["coulomb_torque"] + gm["pressure_friction"] * kd * p
        extreme = -(gm["breakaway_ratio"] - 1.0) * coulomb * math.sqrt(2.0) * math.exp(-0.5) / ws
        assert extreme < _slope(p, creep, rig) < 0.0
    hold = _slope(psi_to_pa(600.0), c * psi_to_pa(600.0) / kd, rig)
    np.testing.assert_allclose(hold, -0.026, rtol=0.05)  # the value docs/ENVIRONMENTS.md §5 quotes
