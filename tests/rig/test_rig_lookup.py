"""The pressure controller's torque look-up near the line-loss floor (thesis pp. 32, 37, 44)."""

import numpy as np
import pytest

from hilqual.rig import PortSetup, Scenario, calibrated_tables, simulate
from hilqual.rig.controllers import _highest_holding_speed, lookup_torque
from hilqual.units import psi_to_pa

GRID = np.array([-80.0, -6.0, 6.0, 40.0, 80.0, 157.0])
FLOOR = np.array([0.0, 0.0, 0.0, 1.0e6, 2.0e6, 4.0e6])  # [Pa]


@pytest.mark.parametrize("pressure, expected", [
    (5.0e6, np.inf),  # held at every speed
    (4.0e6, np.inf),
    (3.0e6, 80.0 + 0.5 * 77.0),  # between the 80 and 157 rad/s floors
    (2.0e6, 80.0 + 0.0),
    (1.5e6, 40.0 + 0.5 * 40.0),
    (0.5e6, 6.0 + 0.5 * 34.0),
    (0.0, 6.0),
])
def test_highest_holding_speed_interpolates_the_floor(pressure, expected):
    assert _highest_holding_speed(GRID, FLOOR, pressure) == pytest.approx(expected)


def test_calibrated_floor_rises_with_speed(rig):
    """p. 44: the line loss grows with flow, so the lowest pressure shown rises with speed."""
    tables = calibrated_tables(rig)
    positive = tables.speed_grid > 0
    floor = tables.floor_pressure[positive]
    assert np.all(np.diff(floor) >= 0)
    assert floor[-1] > psi_to_pa(300.0)  # at 0.5 normalized the loss is hundreds of psi
    assert np.all(tables.floor_pressure[~positive] == 0.0)


def test_lookup_does_not_read_below_the_floor_at_higher_speed(rig):
    """Past the highest speed that held a desired pressure, the look-up stays at that speed:
    more speed no longer buys a more negative (driving) torque."""
    tables = calibrated_tables(rig)
    p = psi_to_pa(200.0)
    limit = _highest_holding_speed(tables.speed_grid, tables.floor_pressure, p)
    assert 40.0 < limit < 157.0
    at_limit = lookup_torque(tables, p, limit, 30.0)
    for speed in (limit + 1.0, 120.0, 157.0, 300.0):
        assert lookup_torque(tables, p, speed, 30.0) == pytest.approx(at_limit, abs=1e-12)
    assert lookup_torque(tables, p, limit - 20.0, 30.0) != pytest.approx(at_limit, abs=1e-6)


def test_low_pressure_with_flow_holds_without_runaway(rig):
    """Fig. 24 at 2.1 GPM (88 rad/s): a 200 psi hold with the valve metering into the port
    keeps the motor at the flow's speed, the hose above vapour pressure."""
    n = 3000
    scenario = Scenario(3.0, port_a=PortSetup("pressure", np.full(n, psi_to_pa(200.0)),
                                              initial_pressure=psi_to_pa(200.0)),
                        port_b=PortSetup("speed", np.zeros(n)), valve_command=4.7)
    trace = simulate(rig, scenario)
    late = trace.iloc[2000:]
    assert late["speed_a_rad_s"].max() < 100.0  # 2.1 GPM is 88 rad/s
    assert late["pressure_hose_a_pa"].mean() > 0.0
    assert abs(late["pressure_a_pa"].mean() - psi_to_pa(200.0)) < psi_to_pa(10.0)


def test_initial_speed_starts_the_motor_turning(rig):
    trace = simulate(rig, Scenario(0.01, port_a=PortSetup("torque", 0.0, initial_speed=50.0),
                                   supply="off"))
    assert trace["speed_a_rad_s"].iloc[0] == pytest.approx(50.0, rel=0.05)


def test_second_design_table_holds_its_pressure_on_the_bench(rig):
    """p. 32: the lookup + D design's table gives "a torque that would yield that pressure in
    steady state" on the bench it was made on (Fig. 12, 3.5 GPM regulated into the motor): with
    no proportional or integral term the hold lands on the desired pressure, the running motor's
    friction included (read at standstill it held about 60 psi high)."""
    gpm = 6.30901964e-5
    for desired in (300.0, 500.0):
        scenario = Scenario(2.0, port_a=PortSetup("pressure", psi_to_pa(desired), initial_pressure=psi_to_pa(desired),
                                                  initial_speed=3.5 * gpm / rig["gear_motor.displacement"]),
                            pressure_design="P2", supply="off", bench_flow_a=3.5 * gpm,
                            bench_supply_pressure_a=psi_to_pa(1000.0), bench_regulated_a=True)
        late = simulate(rig, scenario).iloc[1000:]
        assert abs(late["pressure_true_a_pa"].mean() - psi_to_pa(desired)) < psi_to_pa(10.0), desired
