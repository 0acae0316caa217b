"""The environments run on the simulated rig: what the twin reproduces.

Each test builds its scenario here (the catalogue's experiments are separate) and checks a
contrast the thesis reports.  Known misses of the twin are described in docs/ENVIRONMENTS.md,
not hidden by loose tolerances here.
"""

import numpy as np
import pytest

from hilqual.environments.dispatch import make_environment_on_rig
from hilqual.metrics import oscillation_metrics
from hilqual.rig import PortSetup, Scenario, calibrated_tables, simulate
from hilqual.rig.twin import quiet_rig
from hilqual.units import PSI_PA

PSI = PSI_PA  # [Pa]


def environment(rig, name, **config):
    return make_environment_on_rig(name, config, rig)


def run(rig, env, valve, duration, tables=None):
    both = dict(port_a=PortSetup("environment"), port_b=PortSetup("environment"))
    return simulate(rig, Scenario(duration, valve_command=valve, environment=env, **both),
                    tables=tables)


def cylinder_valve(n):
    """Thesis Figs. 44-50: 5.25 V, then 5.2 V (more flow into the rod side), back to 5.25 V."""
    valve = np.full(n, 6.0)
    valve[1000:], valve[4000:], valve[7000:] = 5.25, 5.2, 5.25
    return valve


@pytest.fixture(scope="module")
def cylinder_runs(rig):
    valve = cylinder_valve(10000)
    cases = {
        "C1": ("infinite_cylinder_flow_to_pressure", {}),
        "C2": ("infinite_cylinder_flow_to_pressure", {"mass": "70000 lbf*s/normalized"}),
        "C3": ("infinite_cylinder_pressure_to_flow", {}),
        "C4": ("infinite_cylinder_pressure_to_flow", {"mass": "1000 lbf*s/normalized"}),
        "C5": ("infinite_cylinder_pressure_to_flow", {"viscous_friction": "-2700 lbf/normalized"}),
    }
    return {key: run(rig, environment(rig, name, **cfg), valve, 10.0) for key, (name, cfg) in cases.items()}


@pytest.fixture(scope="module")
def quiet_cylinder_runs(rig):
    """C3-C5 on the twin run quiet (noise, quantisation and gear ripple off, the nominal rig's
    tables): the rod pressure's decay is the loop's and the virtual mass's alone, which a
    property of their dynamics reads without a noise realisation's stray extrema."""
    quiet, tables = quiet_rig(rig), calibrated_tables(rig)
    valve = cylinder_valve(10000)
    cases = {"C3": {}, "C4": {"mass": "1000 lbf*s/normalized"},
             "C5": {"viscous_friction": "-2700 lbf/normalized"}}
    return {key: run(quiet, environment(quiet, "infinite_cylinder_pressure_to_flow", **cfg),
                     valve, 10.0, tables) for key, cfg in cases.items()}


def torque_noise_share(trace, port="a", window=slice(3000, 4000)):
    """std of the torque command / available torque over a steady window [1]."""
    return trace[f"torque_cmd_{port}_nm"].to_numpy()[window].std() / 19.5


def test_flow_to_pressure_is_far_noisier_than_pressure_to_flow(cylinder_runs):
    """C1 vs C3 (Figs. 44, 48): the inverse-dynamics causality drowns in torque noise."""
    assert torque_noise_share(cylinder_runs["C1"]) >= 3 * torque_noise_share(cylinder_runs["C3"])
    # "smooth and relatively noise free", over 5-7 s (steady at 5.2 V): at 2.2-3.3 s the mass
    # overruns, the rod hose parts at its vapour floor, and the re-pressurisation once the void
    # has refilled (3.3 s) is a transient inside 3-4 s (10.2 % there), not noise
    assert torque_noise_share(cylinder_runs["C3"], window=slice(5000, 7000)) < 0.10


def test_heavier_virtual_mass_is_noisier_still(cylinder_runs):
    """C2 vs C1 (Figs. 44-45): at 70,000 lb 'the noise consumed almost the entire torque'."""
    c1, c2 = (torque_noise_share(cylinder_runs[k], window=slice(4000, 6000)) for k in ("C1", "C2"))
    assert c2 > c1 + 0.05
    assert c2 > 0.9


def test_flow_to_pressure_quiet_when_virtual_mass_is_light_on_the_shaft(rig):
    """The inverse-dynamics loop gain is the virtual mass reflected to the rod motor's shaft
    over the shaft's own inertia (docs/ENVIRONMENTS.md): with the same valve steps, a
    virtual mass reflected at a tenth of the unit's inertia stays quiet, the thesis's
    30,000 lb (reflected at ~23x) does not.  Quiet: the light mass's torque noise share is
    0.153-0.155 at 0.125-1 ms sub-steps (the first-order scheme before gave 0.11-0.15, moving
    with the sub-step); the heavy one's more than three times that."""
    unit_inertia = rig["motor.rotor_inertia"] + rig["motor.coupling_inertia"] + rig["gear_motor.inertia"]
    light = environment(rig, "infinite_cylinder_flow_to_pressure", mass="130 lbf*s/normalized")
    heavy = environment(rig, "infinite_cylinder_flow_to_pressure")
    assert light.reflected_inertia_kg_m2 / unit_inertia == pytest.approx(0.1, rel=0.05)
    assert heavy.reflected_inertia_kg_m2 / unit_inertia == pytest.approx(23.2, rel=0.05)
    valve = cylinder_valve(10000)
    quiet, loud = (torque_noise_share(run(rig, env, valve, 10.0), window=slice(4000, 6000))
                   for env in (light, heavy))
    assert quiet < 0.2
    assert loud > 3 * quiet


def test_pressure_to_flow_rod_pressure_spikes_on_flow_increase(cylinder_runs):
    """C3 (Fig. 48): more flow into the rod side pushes the rod pressure up."""
    p = cylinder_runs["C3"]["pressure_a_pa"].to_numpy()
    before, after = p[3500:4000].mean(), p[4000:5000].max()
    assert after > before + 100 * PSI


def test_lighter_mass_smaller_spike(cylinder_runs):
    """C4 vs C3 (Fig. 49): 1,000 instead of 30,000 lbs needs less pressure to accelerate."""
    spike = {k: cylinder_runs[k]["pressure_a_pa"].to_numpy()[4000:5000].max() for k in ("C3", "C4")}
    assert spike["C4"] < spike["C3"]


def test_pressure_to_flow_rod_pressure_dives_on_flow_decrease(rig, cylinder_runs):
    """C3 (Fig. 48): less flow, the mass over-runs, the rod pressure dives to ~0 psi (within
    50 psi of vapour pressure)."""
    vapour_gauge = rig["oil.vapour_pressure"] - rig["oil.atmospheric_pressure"]
    dive = cylinder_runs["C3"]["pressure_true_a_pa"].to_numpy()[7000:8500].min()
    assert dive <= vapour_gauge + 50 * PSI


def rod_oscillation(trace):
    """Oscillation of the rod pressure after the flow increase at 4 s (Fig. 48-50)."""
    window = slice(4000, 7000)
    return oscillation_metrics(trace["time_s"].to_numpy()[window], trace["pressure_a_pa"].to_numpy()[window])


def test_lighter_mass_oscillates_faster(quiet_cylinder_runs):
    """C4 vs C3 (Fig. 49): 'the natural frequency of the system has increased'."""
    runs = quiet_cylinder_runs
    assert rod_oscillation(runs["C4"]).frequency_hz > 2 * rod_oscillation(runs["C3"]).frequency_hz


def test_negative_friction_decays_slower(quiet_cylinder_runs):
    """C5 vs C3 (Fig. 50): negative virtual friction cancels part of the valve's damping.

    Slower in time, as the catalogue's C5 row measures it (decay_time_s): the damping ratios
    of the 1.2 cycles in the window are too close to order (0.29 vs 0.30 with the floor clamp,
    0.31 vs 0.31 with the hose keeping its vapour void, whose C5 trough now parts at the floor).
    """
    def decay_time_s(o):  # 1 / (zeta * w_n), as hilqual.qualify.measure computes the row
        return 1.0 / (o.damping_ratio * 2.0 * np.pi * o.natural_frequency_hz)

    c3 = rod_oscillation(quiet_cylinder_runs["C3"])
    c5 = rod_oscillation(quiet_cylinder_runs["C5"])
    assert decay_time_s(c5) > decay_time_s(c3)


def test_pressure_to_flow_motor_speeds_keep_continuity(cylinder_runs):
    """Cap motor speed = -1.37 x rod motor speed (Q_rod/A_rod = Q_cap/A_cap) in steady motion."""
    trace = cylinder_runs["C3"].iloc[3000:4000]
    ratio = trace["ref_speed_b_rad_s"].mean() / trace["ref_speed_a_rad_s"].mean()
    np.testing.assert_allclose(ratio, -1.37, rtol=1e-6)
    np.testing.assert_allclose(trace["speed_b_rad_s"].mean() / trace["speed_a_rad_s"].mean(), -1.37, rtol=0.05)


def test_boom_holds_still_with_the_valve_closed(rig):
    """J = 1000 kg m^2 (the thesis's runs): the boom starts on its holding pressure and stays."""
    trace = run(rig, environment(rig, "backhoe_boom", initial_angle="0.6 rad"), 6.0, 3.0)
    angle = trace["env_boom_angle_rad"].to_numpy()
    assert np.ptp(angle) < 0.02  # [rad] the hoses and the speed loops yield a little
    held = environment(rig, "backhoe_boom", initial_angle="0.6 rad").initial_port_pressures()[0]
    np.testing.assert_allclose(trace["pressure_a_pa"].iloc[1000:].mean(), held, rtol=0.1)


@pytest.fixture(scope="module")
def boom_moves(rig):
    n = 7000
    lowering = np.full(n, 6.0)
    lowering[2000:6000] = 6.7  # > 6 V: into the cap side, the boom lowers (Fig. 54)
    raising = np.full(n, 6.0)
    raising[2000:6000] = 5.3  # < 6 V: into the rod side, the boom rises (Fig. 56)
    return (run(rig, environment(rig, "backhoe_boom", initial_angle="1.1 rad"), lowering, 7.0),
            run(rig, environment(rig, "backhoe_boom", initial_angle="0.4 rad"), raising, 7.0))


def test_lowering_keeps_cap_near_zero_and_rod_rising(boom_moves):
    """B1 (Fig. 54): cap ~0 while lowering; rod pressure rises as the boom goes down."""
    lowering, _ = boom_moves
    angle = lowering["env_boom_angle_rad"].to_numpy()
    assert angle[6000] < angle[2000] - 0.3  # the boom really went down
    assert lowering["pressure_b_pa"].iloc[2500:6000].mean() < 100 * PSI
    rod = lowering["pressure_a_pa"].to_numpy()
    assert rod[5500:6000].mean() > rod[2500:3000].mean()


def test_raising_pressurises_the_cap_and_lowers_the_rod(boom_moves):
    """B2 (Fig. 56, p. 83): 1.37 x the flow leaves the cap through the meter-out orifice, so the
    cap pressure is 'much higher during raising' than while lowering; the rod pressure falls
    as gravity's leverage lessens."""
    lowering, raising = boom_moves
    angle = raising["env_boom_angle_rad"].to_numpy()
    assert angle[6000] > angle[2000] + 0.1
    cap_raising = raising["pressure_b_pa"].iloc[2500:6000].mean()
    assert cap_raising > lowering["pressure_b_pa"].iloc[2500:6000].mean() + 100 * PSI
    rod = raising["pressure_a_pa"].to_numpy()
    assert rod[5500:6000].mean() < rod[2500:3000].mean()


def test_fast_raise_then_stop_spikes_the_cap_and_saturates_the_motor(rig, boom_moves):
    """B5 (Fig. 59): stopping a fast raise spikes the cap far above a slow stop, and the cap
    motor cannot follow the desired speed while its torque is at the limit."""
    _, slow = boom_moves
    n = 5000
    valve = np.full(n, 6.0)
    valve[1000:2200] = 4.0
    fast = run(rig, environment(rig, "backhoe_boom", initial_angle="0.3 rad"), valve, 5.0)
    spike_fast = fast["pressure_b_pa"].iloc[2200:2800].max()
    spike_slow = slow["pressure_b_pa"].iloc[6000:6600].max()
    assert spike_fast > spike_slow + 500 * PSI
    error = (fast["ref_speed_b_rad_s"] - fast["speed_b_rad_s"]).abs()
    saturated = fast["torque_cmd_b_nm"].abs() > 0.99 * rig["amplifier.torque_limit"]
    stop = slice(2200, 2600)
    assert saturated.iloc[stop].any()
    steady_raise = error.iloc[1600:2100].mean()  # tracking while raising, before the stop
    assert error.iloc[stop][saturated.iloc[stop]].mean() > 3 * steady_raise
