"""The thesis's rig behaviour emerges from the physics and timing.

Nothing here is typed into the model: the numbers come out of the motor inertia, the torque
limit, the friction, the hoses and the amplifier's 4 ms clock.  Each tolerance says why.
"""

import numpy as np
import pytest

from hilqual.metrics import step_metrics
from hilqual.rig import PortSetup, Scenario, calibrated_tables, simulate

from hilqual.units import psi_to_pa

PSI = psi_to_pa(1.0)  # [Pa]

STEP_AT = 1.0  # [s] the step time: a multiple of the 4 ms amplifier clock (Fig. 37 shows 9 ms)


def speed_step(rig, size=-0.1, duration=1.6):
    """Speed step from rest of ``size`` normalized, the motor pumping through the open valve."""
    n = int(round(duration * 1000))
    ref = np.zeros(n)
    ref[int(STEP_AT * 1000):] = size * rig["motor.nominal_speed"]
    return simulate(rig, Scenario(duration, port_a=PortSetup("speed", ref), valve_command=9.0, supply="regulated"))


def speed_settling_s(rig):
    trace = speed_step(rig)
    result = step_metrics(trace["time_s"], trace["speed_meas_a_rad_s"], t_step=STEP_AT, band=0.05)
    return result.settling_time_s


def highest_zero_flow_pressure(rig, targets_psi):
    """Highest mean pressure held with the valve closed over a set of desired pressures [Pa]."""
    held = []
    for target in targets_psi:
        p = target * PSI
        trace = simulate(rig, Scenario(3.0, port_a=PortSetup("pressure", p, initial_pressure=p), supply="off"))
        held.append(trace["pressure_a_pa"].iloc[2000:].mean())
    return max(held)


def test_speed_step_settles_in_25_to_60_ms(rig):
    """S3 (Fig. 36): ~40 ms.  Band 25-60 ms: the thesis reads ~40 ms off a plot; +-50 %."""
    settling = speed_settling_s(rig)
    assert 0.025 <= settling <= 0.060


def test_first_detected_speed_change_after_full_torque(rig):
    """S4 (Fig. 37): 9 ms from full-torque command to detected speed change.

    The step is issued on an amplifier tick; 7-11 ms allows for detection within +-2 ms (one
    controller step either side of the 4 + 4 ms + sample pipeline).
    """
    trace = speed_step(rig)
    k0 = int(STEP_AT * 1000)
    torque = trace["torque_cmd_a_nm"].to_numpy()
    assert abs(torque[k0]) >= 0.99 * rig["amplifier.torque_limit"]  # full torque at once
    speed = trace["speed_meas_a_rad_s"].to_numpy()
    first_change = k0 + int(np.flatnonzero(speed[k0:] != speed[k0])[0])
    delay_ms = first_change - k0
    assert 7 <= delay_ms <= 11


def test_highest_zero_flow_pressure(rig):
    """R7 (p. 44): ~1600 psi at zero flow.  Band 1400-1800 psi (+-12 %): friction and leakage
    set it, both calibrated within their plausible ranges."""
    highest = highest_zero_flow_pressure(rig, (1200, 1500, 1800, 2100))
    assert 1400 * PSI <= highest <= 1800 * PSI


def test_leakage_compensation_below_0_005_normalized(rig):
    """R11 (Fig. 33): the speed that compensates leakage at 1500 psi is < 0.005 normalized."""
    tables = calibrated_tables(rig)
    compensation = abs(tables.leakage_speed_per_pa * 1500 * PSI) / rig["motor.nominal_speed"]
    assert 0.0 < compensation < 0.005
    p = 1500 * PSI
    trace = simulate(rig, Scenario(3.0, port_a=PortSetup("pressure", p, initial_pressure=p), supply="off"))
    creep = abs(trace["speed_meas_a_rad_s"].iloc[1000:].mean()) / rig["motor.nominal_speed"]
    assert creep < 0.005


def test_doubling_motor_inertia_slows_the_speed_step(rig):
    """Sensitivity: twice the motor inertia lengthens the settling by >= 20 %."""
    base = speed_settling_s(rig)
    heavier = rig.with_overrides({"motor.rotor_inertia": f"{2 * rig['motor.rotor_inertia']} kg*m^2"})
    assert speed_settling_s(heavier) >= 1.2 * base


@pytest.mark.slow
def test_halving_torque_limit_halves_zero_flow_pressure(rig):
    """Sensitivity: half the torque limit lowers the zero-flow maximum about proportionally
    (ratio 0.4-0.6: friction does not halve with it)."""
    full = highest_zero_flow_pressure(rig, (1200, 1500, 1800, 2100))
    weak = rig.with_overrides({"amplifier.torque_limit": f"{rig['amplifier.torque_limit'] / 2} N*m"})
    half = highest_zero_flow_pressure(weak, (600, 750, 900, 1050))
    assert 0.4 <= half / full <= 0.6
