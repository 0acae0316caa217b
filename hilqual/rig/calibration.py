"""Calibration runs: the harness makes its lookup tables on the plant, as the thesis did.

- Moog table (p. 59): with the supply regulated, the steady Moog command, pressure drop and
  turbine flow give the valve's flow gain, and the orifice meter's coefficient.
- Leakage compensation (Fig. 33, p. 53): "determined by recording the average speed
  necessary to maintain a certain pressure at zero flow" -- zero-flow holds under the PID
  pressure controller; a line through the origin fits speed against pressure.
- Torque map (Figs. 19-20, pp. 37-39): steady torque that holds a pressure at a given motor
  speed and oil temperature, measured with a flow source on the port (the bench of Fig. 12)
  and the PID controller driving the pressure error to zero, the motor already turning with
  the flow.  Only steady holds count; the lowest pressure held at each absorbing speed is
  that speed's floor (the line loss between transducer and motor, p. 44), which the
  look-up respects (:func:`hilqual.rig.controllers.lookup_torque`).
- Low-speed compensation (Fig. 21, p. 40): "recording the increased input pressure necessary
  to achieve a certain desired pressure" at zero flow with the final controller.
- The second design's table (p. 32: pressure to torque only, "a torque that would yield that
  pressure in steady state"): the same holds on the development bench it was made on (Fig. 12:
  the Moog regulated to 3-4 GPM straight into the motor, the transducer at the motor), so its
  torques carry the running motor's friction and no line loss.

Tables are cached by the rig's hash and by a hash of the compiled model's source (this module
included), so a changed rig or a changed model recalibrates.  Calibration runs use a fixed seed: the tables are deterministic.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import numpy as np

from hilqual._jit_cache import cache_root, source_hash
from hilqual.rig.controllers import Tables
from hilqual.rig.params import RigParameters
from hilqual.rig.scenario import PortSetup, Scenario, nominal_tables, run_scenario
from hilqual.units import PSI_PA, gpm_to_m3_s

__all__ = ["calibrated_tables", "calibrate"]

CALIBRATION_SEED = 12345
PSI = PSI_PA  # [Pa] per psi: the grids below are written as the thesis wrote them

#: desired pressures of the torque map and the low-speed table [psi] (Fig. 24 range and beyond)
PRESSURE_GRID_PSI = (0.0, 100.0, 200.0, 300.0, 450.0, 600.0, 900.0, 1200.0, 1500.0, 1800.0, 2100.0)
#: motor speeds of the torque map [rad/s] (+-0.5 normalized; low speeds for Fig. 21; 88.2 rad/s
#: = 2.1 GPM, the flow of the thesis's pressure tests (Fig. 24): a lab calibrates at the flow
#: it tests.  Without that row the table at 2.1 GPM is interpolated towards 157 rad/s, where
#: 200 psi lies below the line-loss floor and the row is extrapolated: the 200 psi stair of
#: P5 then moved by up to 25 psi with the details of that extrapolation)
SPEED_GRID = (-157.0, -80.0, -40.0, -15.0, -6.0, 6.0, 15.0, 40.0, 80.0, 88.2, 157.0)
#: oil temperatures of the torque map [degC] (Fig. 19: two temperature curves)
TEMPERATURE_GRID = (30.0, 45.0)
#: the Fig. 12 bench's flow, which the second design's table was made with [GPM] (p. 28:
#: "approximately 3-4 GPM"; the catalogue's P1 and P2 run there)
BENCH_FLOW_GPM = 3.5
#: zero-flow hold pressures for the leakage fit [psi]
LEAKAGE_PRESSURES_PSI = (300.0, 600.0, 900.0, 1200.0)

HOLD_S = 1.6  # [s] each calibration run
#: a torque-map hold counts when its true pressure varies by less than this share of the
#: pressure, or this floor (the P1 loop's noise-driven ripple is 20-30 psi std) [1], [Pa]
STEADY_SHARE, STEADY_FLOOR_PA = 0.1, 4.0e5
AVERAGE_FROM_S = 0.8  # [s] averaging window start (steady part)

def calibrated_tables(rig: RigParameters) -> Tables:
    """The rig's calibrated tables: from the cache folder, or fresh calibration runs.

    The tables depend on the rig's values and on the code that ran the calibration (the plant,
    the controllers and this module): a change of either recalibrates.  The disk is the only
    cache (a few milliseconds to read), so nothing is kept between runs in a process.
    """
    key = f"{rig.sha256[:16]}-{source_hash()}"
    path = cache_root() / "calibration" / f"tables-{key}.npz"
    tables = _load(path)
    if tables is None:
        tables = calibrate(rig)
        _save(path, tables)
    return tables


def calibrate(rig: RigParameters) -> Tables:
    """Run the calibration experiments on the simulated plant and build the tables."""
    base = nominal_tables(rig)
    moog_gain, orifice = _calibrate_supply(rig, base)
    base = base._replace(moog_gain=moog_gain, orifice_coefficient=orifice)
    leakage = _calibrate_leakage(rig, base)
    base = base._replace(leakage_speed_per_pa=leakage)
    torque, floor = _calibrate_torque_map(rig, base)
    tables = base._replace(
        pressure_grid=np.array(PRESSURE_GRID_PSI) * PSI,
        speed_grid=np.array(SPEED_GRID, dtype=float),
        temperature_grid=np.array(TEMPERATURE_GRID, dtype=float),
        torque=torque, floor_pressure=floor,
        low_speed_adjustment=np.zeros(len(PRESSURE_GRID_PSI)),
        bench_torque=_calibrate_bench_row(rig, base),
    )
    return tables._replace(low_speed_adjustment=_calibrate_low_speed(rig, tables))


def _steady_part(trace, column: str) -> np.ndarray:
    """``column`` over the averaging window of a calibration run (from AVERAGE_FROM_S on)."""
    return trace[column].to_numpy()[int(AVERAGE_FROM_S * 1000):]


def _steady(trace, column: str) -> float:
    return float(_steady_part(trace, column).mean())


def _isothermal(rig: RigParameters, temperature_c: float) -> RigParameters:
    """The rig with its oil held at one temperature (a calibration runs at a set temperature)."""
    return rig.with_overrides({"thermal.heat_capacity": "1e15 J/K",
                               "thermal.initial_temperature": f"{temperature_c} degC"})


def _calibrate_supply(rig: RigParameters, tables: Tables) -> tuple[float, float]:
    trace = run_scenario(rig, Scenario(HOLD_S, supply="regulated"), seed=CALIBRATION_SEED, tables=tables)
    flow = _steady(trace, "flow_turbine_m3_s")
    command = _steady(trace, "moog_cmd")
    p_up = _steady_part(trace, "pressure_upstream_pa")
    moog_drop = rig["supply.source_pressure"] - p_up.mean()
    orifice_drop = (p_up - _steady_part(trace, "supply_pressure_pa")).mean()
    return flow / (command * math.sqrt(moog_drop)), flow / math.sqrt(orifice_drop)


def _zero_flow_hold(rig: RigParameters, tables: Tables, pressure: float, design: str):
    scenario = Scenario(HOLD_S, port_a=PortSetup("pressure", pressure, initial_pressure=pressure),
                        valve_command=rig["valve.neutral_command"], pressure_design=design, supply="off")
    return run_scenario(rig, scenario, seed=CALIBRATION_SEED, tables=tables)


def _calibrate_leakage(rig: RigParameters, tables: Tables) -> float:
    pressures = np.array(LEAKAGE_PRESSURES_PSI) * PSI
    speeds = np.array([_steady(_zero_flow_hold(rig, tables, p, "P1"), "speed_meas_a_rad_s") for p in pressures])
    return float(np.dot(pressures, speeds) / np.dot(pressures, pressures))  # least squares through 0


def _calibrate_torque_map(rig: RigParameters, tables: Tables) -> tuple[np.ndarray, np.ndarray]:
    """The torque map [nT, nW, nP] and, per speed, the lowest pressure held [nW] (its floor)."""
    pressures = np.array(PRESSURE_GRID_PSI) * PSI
    kd = rig["gear_motor.displacement"]
    limit = 0.98 * rig["amplifier.torque_limit"]
    torque = np.empty((len(TEMPERATURE_GRID), len(SPEED_GRID), len(pressures)))
    floor = np.zeros(len(SPEED_GRID))
    for it, temperature in enumerate(TEMPERATURE_GRID):
        hot = _isothermal(rig, temperature)
        for iw, speed in enumerate(SPEED_GRID):
            row = np.full(len(pressures), np.nan)
            for ip, pressure in enumerate(pressures):
                # the motor already turning with the bench flow: no start-up transient
                scenario = Scenario(HOLD_S, port_a=PortSetup("pressure", pressure, initial_pressure=pressure,
                                                             initial_speed=speed),
                                    pressure_design="P1", supply="off", bench_flow_a=kd * speed)
                row[ip] = _held_torque(run_scenario(hot, scenario, seed=CALIBRATION_SEED, tables=tables),
                                       pressure, limit)
            torque[it, iw] = _fill_row(pressures, row, kd)
            good = np.flatnonzero(np.isfinite(row))
            if speed > 0 and good.size:
                floor[iw] = max(floor[iw], pressures[good[0]])  # the hotter oil may hold less
    return torque, floor


def _held_torque(trace, pressure: float, limit: float) -> float:
    """The steady torque [N*m] of a hold of ``pressure`` [Pa], or NaN where it was not held.

    A run chattering near the line-loss floor can average to the right pressure with the wrong
    torque, and one at the torque limit holds nothing: only a steady hold counts.
    """
    tau = _steady(trace, "torque_cmd_a_nm")
    reached = abs(_steady(trace, "pressure_a_pa") - pressure) < 0.02 * max(pressure, 5e5)
    held = _steady_part(trace, "pressure_true_a_pa")
    steady = held.std() < max(STEADY_SHARE * pressure, STEADY_FLOOR_PA)
    return tau if abs(tau) < limit and reached and steady else math.nan


def _calibrate_bench_row(rig: RigParameters, tables: Tables) -> np.ndarray:
    """The second design's table [nP] (p. 32): steady torque holding each grid pressure on the
    Fig. 12 bench at the first grid temperature, the motor turning with the bench's flow.

    The bench's Moog is regulated to its flow, so the supply it throttles only has to exceed
    the port: the rig's own supply (``supply.source_pressure``) serves every grid pressure below
    it; the rest is extended linearly (:func:`_fill_row`).
    """
    pressures = np.array(PRESSURE_GRID_PSI) * PSI
    kd = rig["gear_motor.displacement"]
    flow = BENCH_FLOW_GPM * gpm_to_m3_s(1.0)
    supply = rig["supply.source_pressure"]
    limit = 0.98 * rig["amplifier.torque_limit"]
    hot = _isothermal(rig, TEMPERATURE_GRID[0])
    row = np.full(len(pressures), np.nan)
    for ip, pressure in enumerate(pressures):
        if pressure >= supply:
            continue
        scenario = Scenario(HOLD_S, port_a=PortSetup("pressure", pressure, initial_pressure=pressure,
                                                     initial_speed=flow / kd),
                            pressure_design="P1", supply="off", bench_flow_a=flow,
                            bench_supply_pressure_a=supply, bench_regulated_a=True)
        row[ip] = _held_torque(run_scenario(hot, scenario, seed=CALIBRATION_SEED, tables=tables), pressure, limit)
    return _fill_row(pressures, row, kd)


def _fill_row(pressures: np.ndarray, row: np.ndarray, kd: float) -> np.ndarray:
    """Extend a torque row past pressures the motor could not hold (torque limit).

    Linear in pressure (p. 32: "pressure was approximately linear with applied torque"): the
    last two held points are extended; with fewer than two, the ideal slope k_d is used.
    """
    good = np.flatnonzero(np.isfinite(row))
    if good.size == 0:
        return kd * pressures
    if good.size == 1:
        return row[good[0]] + kd * (pressures - pressures[good[0]])
    slope, intercept = np.polyfit(pressures[good], row[good], 1)
    filled = row.copy()
    missing = ~np.isfinite(row)
    filled[missing] = slope * pressures[missing] + intercept
    return filled


def _calibrate_low_speed(rig: RigParameters, tables: Tables, passes: int = 2) -> np.ndarray:
    """Desired-pressure adjustment at zero flow, refined over ``passes`` iterations."""
    adjustment = np.zeros(len(PRESSURE_GRID_PSI))
    pressures = np.array(PRESSURE_GRID_PSI) * PSI
    reachable = np.ones(len(pressures), dtype=bool)
    for _ in range(passes):
        current = tables._replace(low_speed_adjustment=adjustment.copy())
        for ip, pressure in enumerate(pressures):
            if pressure <= 0.0 or not reachable[ip]:
                continue
            trace = _zero_flow_hold(rig, current, pressure, "P3")
            if abs(_steady(trace, "torque_cmd_a_nm")) > 0.98 * rig["amplifier.torque_limit"]:
                reachable[ip] = False  # beyond the zero-flow maximum (R7): no adjustment helps
                continue
            adjustment[ip] += pressure - _steady(trace, "pressure_a_pa")
    last = np.flatnonzero(reachable)[-1]
    adjustment[~reachable] = adjustment[last]
    return adjustment


def _load(path: Path) -> Tables | None:
    try:
        with np.load(path) as data:
            return Tables(
                pressure_grid=data["pressure_grid"], speed_grid=data["speed_grid"],
                temperature_grid=data["temperature_grid"], torque=data["torque"],
                floor_pressure=data["floor_pressure"],
                low_speed_adjustment=data["low_speed_adjustment"], bench_torque=data["bench_torque"],
                leakage_speed_per_pa=float(data["leakage_speed_per_pa"]),
                moog_gain=float(data["moog_gain"]), orifice_coefficient=float(data["orifice_coefficient"]),
            )
    except (OSError, KeyError, ValueError):
        return None


def _save(path: Path, tables: Tables) -> None:
    """Write atomically (temporary file, then rename): a crash leaves no half-written cache."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz")
        with os.fdopen(fd, "wb") as handle:
            np.savez(handle, **tables._asdict())
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only cache only costs a recalibration next time
