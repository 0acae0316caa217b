"""Physics invariants of the simulated rig."""

import math

import numpy as np
import pytest

from hilqual.errors import InputError
from hilqual.rig import PortSetup, Scenario, calibrated_tables, simulate
from hilqual.rig.integrator import advance, substep_constants
from hilqual.rig.plant import (NAUX, NJ, NU, NX, P_A, TH_A, TQ_A, U_BENCH_A, U_BENCH_B, U_TQ_A, U_VALVE, W_A, initial_state,
                               plant_params, plant_rhs)
from hilqual.rig.physics import displacement_factor, effective_bulk_modulus, leakage_factor, viscosity_ratio

from hilqual.units import gpm_to_m3_s, psi_to_pa

PSI = psi_to_pa(1.0)  # [Pa]
GPM = gpm_to_m3_s(1.0)  # [m^3/s]


def test_zero_flow_hold_balances_torque_within_friction(rig):
    """Valve closed, 800 psi held: mean torque = k_d * mean hose pressure, within friction and
    the displacement ripple (a creeping shaft sits at one angle for long, so the gear unit's
    torque k_d f(theta) p differs from k_d p by up to the ripple's largest deviation of f from 1:
    2/3 of the tooth ripple below the mean (physics.displacement_factor))."""
    p = 800 * PSI
    trace = simulate(rig, Scenario(3.0, port_a=PortSetup("pressure", p, initial_pressure=p), supply="off"))
    steady = trace.iloc[1500:]
    kd = rig["gear_motor.displacement"]
    hydraulic = kd * steady["pressure_hose_a_pa"].mean()
    torque = steady["torque_a_nm"].mean()
    gm = rig.section("gear_motor")
    ripple = 2.0 / 3.0 * gm["displacement_ripple"]
    # the largest friction the shaft can carry: breakaway level at this pressure
    static = gm["breakaway_ratio"] * (gm["coulomb_torque"] + gm["pressure_friction"] * kd * p)
    assert abs(torque - hydraulic) <= static + ripple * hydraulic
    assert abs(torque - hydraulic) < 0.2 * hydraulic


def test_normalized_speed_is_7_53_gpm(rig):
    """3000 rpm <-> 7.53 GPM within 1 % (R3, Fig. 25 caption), measured as valve-port flow."""
    omega = rig["motor.nominal_speed"]
    trace = simulate(rig, Scenario(1.5, port_a=PortSetup("speed", -omega), valve_command=9.0, supply="regulated"))
    steady = trace.iloc[1000:]
    flow_gpm = -steady["flow_a_m3_s"].mean() / GPM  # pumped out of the port through the valve
    np.testing.assert_allclose(flow_gpm, 7.53, rtol=0.01)
    np.testing.assert_allclose(rig["gear_motor.displacement"] * omega / GPM, 7.53, rtol=0.01)


def test_volume_continuity_of_a_hose(rig):
    """Integrated net flow into a hose equals the stored volume change (V/beta) dp.

    A bench flow fills port A against a pumping motor (the shaft rings against the hose and
    sticks at times); the stored volume is computed from the pressure path with the
    bulk-modulus law, the flows from the displacement and leakage laws.  Tolerance: 0.5 % of
    the volume that moved (the integral of |net flow|): first-order sub-steps evaluated at
    each sub-step's start.
    """
    P = plant_params(rig)
    x = initial_state(rig)
    x[P_A] = 2e6
    u = np.zeros(NU)
    u[U_VALVE] = 6.0
    u[U_BENCH_A] = 2e-5
    u[U_BENCH_B] = math.nan
    u[U_TQ_A] = x[TQ_A] = 12.0  # [N*m] the electric torque pushes the shaft to pump into the hose
    dx, jac, aux, scratch = np.zeros(NX), np.zeros(NJ), np.zeros(NAUX), np.zeros(NAUX)
    h = rig["timing.plant_substep"]
    inflow = stored = moved = 0.0
    for _ in range(4000):
        plant_rhs(x, u, P, dx, jac, aux)
        mu = viscosity_ratio(x[14], P.reference_temperature, P.viscosity_coefficient)
        kd = P.displacement * displacement_factor(x[TH_A], P.tooth_count, P.displacement_ripple)
        leak = P.leakage / mu * leakage_factor(x[TH_A], P.tooth_count, P.leakage_ripple, P.leakage_sharpness,
                                              P.once_per_rev_leakage) * x[P_A]
        net = u[U_BENCH_A] - kd * x[W_A] - leak
        p_before = x[P_A]
        advance(x, u, P, substep_constants(P, h), 1, dx, jac, aux, scratch)
        p_mid = 0.5 * (p_before + x[P_A])
        beta = effective_bulk_modulus(p_mid + P.atmospheric, P.bulk_modulus, P.air_pressure)
        inflow += net * h
        moved += abs(net) * h
        stored += P.hose_volume / beta * (x[P_A] - p_before)
    assert x[P_A] > 4e6  # the hose really pressurised
    assert abs(stored - inflow) <= 5e-3 * moved


def test_deadband_gives_no_flow(rig):
    """A command inside the deadband (5.5-6.5 V, R14) gives exactly no flow; outside it does."""
    ports = dict(port_a=PortSetup("pressure", 300 * PSI, initial_pressure=300 * PSI),
                 port_b=PortSetup("pressure", 300 * PSI, initial_pressure=300 * PSI))
    inside = simulate(rig, Scenario(1.0, valve_command=5.55, **ports))
    assert np.all(inside["flow_a_m3_s"] == 0.0) and np.all(inside["flow_b_m3_s"] == 0.0)
    outside = simulate(rig, Scenario(1.0, valve_command=5.3, **ports))
    assert outside["flow_a_m3_s"].iloc[500:].mean() > 0.1 * GPM


def test_meter_in_flow_independent_of_load(rig):
    """Pressure-compensated meter-in: 300 psi vs 1200 psi load changes the flow by < 2 %."""
    flows = []
    for load in (300 * PSI, 1200 * PSI):
        trace = simulate(rig, Scenario(2.0, port_a=PortSetup("pressure", load, initial_pressure=load), valve_command=4.7))
        flows.append(trace["flow_a_m3_s"].iloc[1000:].mean())
    assert flows[0] > 1.5 * GPM
    np.testing.assert_allclose(flows[1], flows[0], rtol=0.02)


def test_no_pressure_below_vapour(rig):
    """A motor absorbing oil from a blocked port cavitates: the hose holds at vapour pressure."""
    trace = simulate(rig, Scenario(1.0, port_a=PortSetup("speed", 20.0), valve_command=6.0, supply="off"))
    vapour_gauge = rig["oil.vapour_pressure"] - rig["oil.atmospheric_pressure"]
    hose = trace["pressure_hose_a_pa"].to_numpy()
    assert hose.min() >= vapour_gauge
    np.testing.assert_allclose(hose[-200:], vapour_gauge)
    for column in ("pressure_hose_b_pa", "supply_pressure_pa", "pressure_upstream_pa"):
        assert trace[column].min() >= vapour_gauge


@pytest.mark.parametrize("command", [4.0, 8.0])
def test_open_centre_gallery_stays_above_load(rig, command):
    """Load sensing: the P gallery sits above the loaded port by about the standby pressure."""
    port = "a" if command < 6 else "b"
    setups = {f"port_{port}": PortSetup("pressure", 600 * PSI, initial_pressure=600 * PSI)}
    trace = simulate(rig, Scenario(2.0, valve_command=command, **setups)).iloc[1000:]
    margin = (trace["supply_pressure_pa"] - trace[f"pressure_true_{port}_pa"]).mean()
    assert 0.5 * rig["valve.standby_pressure"] < margin < 3 * rig["valve.standby_pressure"]


def test_fig12_bench_is_an_orifice_from_its_supply(rig):
    """The Fig. 12 bench: a fixed valve opening from a 1000 psi supply feeds the motor.

    It passes the stated flow at the port's initial pressure, less at a higher pressure
    (Q = k sqrt(p_s - p)), and the transducer reads the motor-side pressure (no line loss).
    """
    def run(pressure_psi):
        p = pressure_psi * PSI
        scenario = Scenario(1.5, port_a=PortSetup("pressure", p, initial_pressure=300 * PSI), supply="off",
                            pressure_design="P1", bench_flow_a=3.5 * GPM, bench_supply_pressure_a=1000 * PSI)
        return simulate(rig, scenario).iloc[1000:]

    low, high = run(300), run(700)
    np.testing.assert_allclose(low["flow_a_m3_s"].mean(), 3.5 * GPM, rtol=0.03)  # sized at 300 psi
    expected = 3.5 * GPM * np.sqrt((1000 - 700) / (1000 - 300))
    np.testing.assert_allclose(high["flow_a_m3_s"].mean(), expected, rtol=0.05)
    np.testing.assert_allclose(high["pressure_true_a_pa"], high["pressure_hose_a_pa"])


def test_fig12_bench_regulated_valve_holds_its_flow(rig):
    """A regulated bench valve (the flow controller's feed-forward on the Moog's pressure drop,
    thesis p. 59) passes its flow whatever the port pressure, where the fixed opening passes
    less at a higher pressure; the transducer still reads the motor-side pressure."""
    def run(pressure_psi):
        scenario = Scenario(1.5, port_a=PortSetup("pressure", pressure_psi * PSI, initial_pressure=300 * PSI),
                            supply="off", pressure_design="P1", bench_flow_a=3.5 * GPM,
                            bench_supply_pressure_a=1000 * PSI, bench_regulated_a=True)
        return simulate(rig, scenario).iloc[1000:]

    for trace in (run(300), run(700)):
        np.testing.assert_allclose(trace["flow_a_m3_s"].mean(), 3.5 * GPM, rtol=0.01)
        np.testing.assert_allclose(trace["pressure_true_a_pa"], trace["pressure_hose_a_pa"])
    with pytest.raises(InputError, match="supply pressure"):
        simulate(rig, Scenario(0.1, port_a=PortSetup("pressure", 300 * PSI), supply="off",
                               bench_flow_a=3.5 * GPM, bench_regulated_a=True))


def test_once_per_rev_leakage_hardly_shows_at_running_speed(rig):
    """The eccentricity's once-per-revolution leakage term (thesis p. 51: the slow variation
    of Fig. 30 is 'another effect at low speed') at the top of its range (0.9) moves the
    bench's 3.5 GPM hold (146 rad/s, where the leakage is 0.15 % of the flow) by about its
    open-loop estimate ``a c p / (w V / beta)`` = 2.2 psi amplitude, where a 1 % displacement
    variation of the shaft would move it by about +-25 psi."""
    from hilqual.rig.twin import quiet_rig

    def hold(value):
        quiet = quiet_rig(rig).with_overrides({"gear_motor.once_per_rev_leakage": str(value)})
        scenario = Scenario(2.0, port_a=PortSetup("pressure", 300 * PSI, initial_pressure=300 * PSI),
                            supply="off", pressure_design="P2", bench_flow_a=3.5 * GPM,
                            bench_supply_pressure_a=1000 * PSI, bench_regulated_a=True)
        return simulate(quiet, scenario, tables=calibrated_tables(rig))["pressure_true_a_pa"].to_numpy()[1000:]

    quiet, eccentric = hold(0.0), hold(0.9)
    assert np.ptp(quiet) < 0.1 * PSI
    assert 1.0 * PSI < np.ptp(eccentric) < 5.0 * PSI


def test_fig12_bench_orifice_damps_the_p2_step(rig):
    """P2 on the Fig. 12 bench with the Moog at a fixed opening: its flow falls as the port
    pressure rises, ``K_c = Q / (2 (p_s - p))`` (Merritt's flow-pressure coefficient,
    ~3e-11 m^3/(s*Pa) at 3.5 GPM and 500 psi of drop), which damps the motor-hose mode that a
    pressure-compensated PVG leaves nearly undamped (``K_c`` ~ 0).  The same step with the
    motor fed by the PVG at 4.7 V (2.1 GPM, the final circuit) overshoots several times more:
    55 % against 8-10 % on the bench (seeds 0-2) when this was written; the bounds leave room
    for the noise.
    """
    from pathlib import Path

    from pydantic import TypeAdapter

    from hilqual.catalogue.loader import load_experiment
    from hilqual.catalogue.schema import Valve, ValveSignal
    from hilqual.suite.runner import run_experiment

    path = Path(__file__).resolve().parents[2] / "experiments" / "P2-pressure-step-lookup-d.toml"
    bench = load_experiment(path)
    assert bench.bench is not None and bench.bench.port == "a" and bench.setup.supply == "off"
    bench = bench.model_copy(update={"bench": bench.bench.model_copy(update={"regulated": False})})
    pvg = bench.model_copy(update={
        "bench": None, "setup": bench.setup.model_copy(update={"supply": "regulated"}),
        "valve": Valve(command=TypeAdapter(ValveSignal).validate_python({"kind": "hold", "value": 4.7}))})

    def overshoot(experiment):
        return run_experiment(experiment, rig, seed=experiment.seed).metrics["overshoot_pct"].value

    on_bench, on_pvg = overshoot(bench), overshoot(pvg)
    assert on_bench < 15.0, on_bench
    assert on_pvg > 3.0 * on_bench, (on_pvg, on_bench)
