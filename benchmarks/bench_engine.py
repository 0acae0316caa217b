"""Speed of the rig engine, printed as ``name: value`` lines.

- ``real_time_factor_full_rig``: simulated seconds per wall second for the full two-port rig
  (both motor units, valve, supply and its flow controller, sensors, temperature, both port
  controllers) on a 10 s speed chirp with the cap port under pressure control; median of 5
  runs after a warm-up, one process.
- ``speedup_vs_solve_ivp``: wall time of the plant integrated by scipy's Radau (rtol 1e-8) over
  the same held inputs, divided by the engine's, on a 2 s run.
- ``cold_start_s``: a fresh Python process importing hilqual and running 1 s of the rig,
  including numba's compilation or cache load and the calibration-table cache.

Run: ``python benchmarks/bench_engine.py``.
"""

from __future__ import annotations

import math
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from hilqual.rig import PortSetup, Scenario, calibrated_tables, load_rig, simulate
from hilqual.units import PSI_PA

PSI = PSI_PA  # [Pa]


def chirp_scenario(rig, duration=10.0):
    t = np.arange(int(duration * 1000)) / 1000.0
    f0, f1 = 0.5, 30.0
    phase = 2 * math.pi * (f0 * t + (f1 - f0) / (2 * duration) * t**2)
    speed = -(0.1 + 0.03 * np.sin(phase)) * rig["motor.nominal_speed"]
    return Scenario(duration, port_a=PortSetup("speed", speed),
                    port_b=PortSetup("pressure", 300 * PSI, initial_pressure=300 * PSI), valve_command=4.7)


def real_time_factor(rig) -> float:
    scenario = chirp_scenario(rig)
    tables = calibrated_tables(rig)
    simulate(rig, scenario, tables=tables)  # warm-up
    walls = []
    for _ in range(5):
        start = time.perf_counter()
        simulate(rig, scenario, tables=tables)
        walls.append(time.perf_counter() - start)
    return scenario.duration_s / statistics.median(walls)


def speedup_vs_solve_ivp(rig) -> float:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "rig"))
    from test_rig_numerics import speed_step_scenario  # the same 2 s run as the test
    from scipy.integrate import solve_ivp

    from hilqual.rig.plant import NAUX, NJ, NU, NX, U_BENCH_A, U_BENCH_B, U_MOOG, U_TQ_A, U_TQ_B, U_VALVE, initial_state, plant_params, plant_rhs
    from hilqual.rig.scenario import _supply_equilibrium

    scenario = speed_step_scenario(rig)
    start = time.perf_counter()
    trace = simulate(rig, scenario)
    engine = time.perf_counter() - start
    P = plant_params(rig)
    x = initial_state(rig)
    _supply_equilibrium(rig, x, rig["supply.flow_reference"])
    dx, jac, aux, u = np.zeros(NX), np.zeros(NJ), np.zeros(NAUX), np.zeros(NU)
    u[U_BENCH_A] = u[U_BENCH_B] = math.nan

    def rhs(_t, y):
        plant_rhs(y, u, P, dx, jac, aux)
        return dx.copy()

    inputs = trace[["torque_amp_a_nm", "torque_amp_b_nm", "valve_cmd_v", "moog_cmd"]].to_numpy()
    start = time.perf_counter()
    for k in range(len(trace)):
        u[U_TQ_A], u[U_TQ_B], u[U_VALVE], u[U_MOOG] = inputs[k]
        x = solve_ivp(rhs, (0.0, 1e-3), x, method="Radau", rtol=1e-8, atol=1e-9).y[:, -1]
    return (time.perf_counter() - start) / engine


def cold_start_s() -> float:
    code = ("import time; t = time.perf_counter(); "
            "from hilqual.rig import load_rig, simulate, Scenario, PortSetup; "
            "simulate(load_rig(), Scenario(1.0, port_a=PortSetup('speed', -31.4), valve_command=9.0)); "
            "print(time.perf_counter() - t)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    rig = load_rig()
    calibrated_tables(rig)  # make sure the caches exist before timing the cold start
    print(f"cold_start_s: {cold_start_s():.2f}")
    print(f"real_time_factor_full_rig: {real_time_factor(rig):.0f}")
    print(f"speedup_vs_solve_ivp: {speedup_vs_solve_ivp(rig):.0f}")


if __name__ == "__main__":
    main()
