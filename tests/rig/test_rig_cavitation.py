"""Mass continuity through cavitation: a hose at its vapour floor keeps the void it opened.

The plant's hose node (hilqual.rig.plant.hose_rates, the discrete vapour-cavity model of
Wylie & Streeter, *Fluid Transients in Systems*, 1993, column separation): at the floor an outflow opens
a void and the pressure holds; an inflow first refills the void, and the pressure rises only
once it is gone.  Before this the floor clamp took the drained oil from nowhere, and a parted
column rebounded at once (the B1-B4 limit cycle at valve neutral; docs/ENVIRONMENTS.md sec. 5).
"""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from hilqual.rig.integrator import advance, substep_constants
from hilqual.rig.physics import effective_bulk_modulus
from hilqual.rig.plant import (
    NAUX,
    NJ,
    NU,
    NX,
    P_A,
    TH_A,
    U_BENCH_A,
    U_BENCH_B,
    U_TQ_A,
    U_VALVE,
    VOID_A,
    W_A,
    hose_rates,
    initial_state,
    plant_params,
)

FLOOR = -0.95e5  # [Pa] gauge, a vapour floor for the pure-function tests


def test_outflow_at_the_floor_opens_a_void_and_holds_the_pressure():
    dp, dvoid = hose_rates(FLOOR, 0.0, -2e-5, 1e-11, FLOOR)
    assert dp == 0.0
    np.testing.assert_allclose(dvoid, 2e-5, rtol=1e-15)  # exactly the outflow


def test_inflow_refills_the_void_before_the_pressure_rises():
    dp, dvoid = hose_rates(FLOOR, 1e-6, 3e-5, 1e-11, FLOOR)
    assert dp == 0.0
    np.testing.assert_allclose(dvoid, -3e-5, rtol=1e-15)


def test_a_full_hose_compresses_as_before():
    dp, dvoid = hose_rates(1e6, 0.0, 3e-5, 1.3e-13, FLOOR)
    np.testing.assert_allclose(dp, 3e-5 / 1.3e-13, rtol=1e-15)
    assert dvoid == 0.0
    # at the floor with no void an inflow raises the pressure at once (the hose was full)
    dp, dvoid = hose_rates(FLOOR, 0.0, 3e-5, 2e-11, FLOOR)
    np.testing.assert_allclose(dp, 3e-5 / 2e-11, rtol=1e-15)
    assert dvoid == 0.0


@settings(max_examples=200, deadline=None)
@given(
    above_floor=st.one_of(st.just(0.0), st.floats(0.0, 3e7)),
    void=st.one_of(st.just(0.0), st.floats(0.0, 1e-4)),
    inflow=st.floats(-1e-3, 1e-3),
    capacitance=st.floats(1e-14, 1e-10),
)
def test_every_state_conserves_the_volume_locally(above_floor, void, inflow, capacitance):
    """C p' - V_void' equals the net inflow in every branch, and a void never coexists with a
    falling or rising pressure (a void exists only at the floor)."""
    pressure = FLOOR + above_floor
    if above_floor > 0.0:
        void = 0.0  # the model never holds a void above the floor
    dp, dvoid = hose_rates(pressure, void, inflow, capacitance, FLOOR)
    np.testing.assert_allclose(capacitance * dp - dvoid, inflow, rtol=1e-12, atol=1e-20)
    assert dp == 0.0 or dvoid == 0.0
    if void > 0.0:
        assert dp == 0.0


def _stored_oil(pressure, P):
    """Oil stored in the hose above its vapour floor [m^3]: the integral of V / beta_eff."""
    def capacitance(p):
        return P.hose_volume / effective_bulk_modulus(p + P.atmospheric, P.bulk_modulus, P.air_pressure)
    return quad(capacitance, P.vapour_gauge, pressure, limit=200)[0]


def test_a_motor_that_drains_a_closed_hose_gets_its_oil_back_only_by_refilling_the_void(rig):
    """The engine's integrator on a closed hose (valve at neutral) with an open-loop torque:
    the shaft drains the hose into a void, then turns back.  Throughout, the oil in the hose
    (stored above the floor minus the void) plus what the motor displaced (k_d * angle) is
    constant, and the pressure sits at the floor for as long as a void is left.

    No leakage, relief or displacement ripple (their flows would enter the balance).  Tolerance:
    2 % of the largest void (the integrator keeps it to about 0.3 % at 1 ms sub-steps: a void
    takes the displacement flow of the mean speed, as the angle does; a void that refills
    within a sub-step hands the rest of its inflow to the pressure; the oil's stiffness enters
    the hose's Jacobian; what is left is the steps' own error on the nonlinear stiffness).
    """
    P = plant_params(rig)._replace(leakage=0.0, relief_gain=0.0, displacement_ripple=0.0,
                                   once_per_rev_leakage=0.0, leakage_ripple=0.0)
    h = rig["timing.plant_substep"]
    x = initial_state(rig)
    x[P_A] = 2e6  # [Pa] a held hose, 290 psi
    u = np.zeros(NU)
    u[U_VALVE] = P.valve_neutral
    u[U_BENCH_A] = u[U_BENCH_B] = math.nan
    dx, jac, aux, aux2 = np.zeros(NX), np.zeros(NJ), np.zeros(NAUX), np.zeros(NAUX)
    balance0 = _stored_oil(x[P_A], P) - x[VOID_A] + P.displacement * x[TH_A]
    balances, voids, pressures, speeds = [], [], [], []
    steps = round(0.4 / h)  # 0.4 s
    for k in range(steps):
        # drain for 0.1 s (the electric torque drives the shaft to absorb), then turn it back
        u[U_TQ_A] = -3.0 if k < steps // 4 else 3.0
        assert advance(x, u, P, substep_constants(P, h), 1, dx, jac, aux, aux2)
        balances.append(_stored_oil(x[P_A], P) - x[VOID_A] + P.displacement * x[TH_A] - balance0)
        voids.append(x[VOID_A])
        pressures.append(x[P_A])
        speeds.append(x[W_A])
    voids, pressures = np.array(voids), np.array(pressures)
    largest = voids.max()
    assert largest > 1e-6, "the run must open a real void (~1 % of the hose)"
    np.testing.assert_allclose(balances, 0.0, atol=0.02 * largest)
    np.testing.assert_allclose(pressures[voids > 0.0], P.vapour_gauge, rtol=0, atol=1e-6)
    # it drained, it came back: after its largest void the void refilled and the hose
    # pressurised again
    after = np.arange(len(voids)) > np.argmax(voids)
    assert np.any(after & (voids == 0.0) & (pressures > 1e6))
    assert min(speeds) < 0.0 < max(speeds)
