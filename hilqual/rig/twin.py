"""The twin in one call: a rig with its calibrated controller tables, and ``simulate``.

:class:`CalibratedRig` is the value the rig and its tables travel as (tables made once by
:mod:`hilqual.rig.calibration`, by the rig's hash); :func:`simulate` runs a scenario on it --
or on a bare rig file, whose tables are then read from the disk cache or calibrated.  This
module is the only one that knows both the engine's run (:mod:`hilqual.rig.scenario`) and the
calibration, which itself runs the engine: no import cycle.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import pandas as pd

from hilqual.rig.calibration import calibrated_tables
from hilqual.rig.controllers import Tables
from hilqual.rig.params import RigParameters, parse_overrides
from hilqual.rig.scenario import Scenario, run_scenario

__all__ = ["CalibratedRig", "calibrated", "simulate", "QUIET_VALUES", "quiet_rig"]

#: The values that run the twin quiet: sensor noise, quantisation and gear ripple off
#: (requirement H1's quiet re-run).  Quanta must stay positive: "tiny" instead of 0.
QUIET_VALUES = {
    "sensors.pressure_noise": "0", "sensors.line_24hz": "0", "sensors.line_75hz": "0",
    "sensors.drift_noise": "0", "sensors.adc_resolution": "1e-6 Pa",
    "sensors.temperature_resolution": "1e-9 K", "amplifier.speed_resolution": "1e-9 rad/s",
    "gear_motor.displacement_ripple": "0", "gear_motor.once_per_rev_leakage": "0",
    "gear_motor.leakage_ripple": "0",
}


class CalibratedRig(NamedTuple):
    """A rig file's values and the controller tables calibrated on them."""

    rig: RigParameters
    tables: Tables


def calibrated(rig: RigParameters) -> CalibratedRig:
    """The rig with its calibrated tables (the disk cache, or calibration runs)."""
    return CalibratedRig(rig, calibrated_tables(rig))


def quiet_rig(rig: RigParameters) -> RigParameters:
    """``rig`` with :data:`QUIET_VALUES`: what is left of its trace is the loop's own motion.

    Run it with ``rig``'s calibrated tables (``simulate(quiet_rig(rig), scenario,
    tables=calibrated_tables(rig))``): calibrated on the quiet rig, the tables would belong
    to another controller.
    """
    return rig.with_parsed(QUIET_VALUES, _quiet_si())


@functools.cache
def _quiet_si() -> dict[str, float]:
    """:data:`QUIET_VALUES` in SI: the same texts on every rig, parsed once."""
    return parse_overrides(QUIET_VALUES, "hilqual.rig.twin.QUIET_VALUES")


def simulate(rig: RigParameters | CalibratedRig, scenario: Scenario, seed: int = 0,
             tables: Tables | None = None) -> pd.DataFrame:
    """Run the simulated rig and return its 1 kHz trace (:func:`hilqual.rig.scenario.run_scenario`).

    Parameters
    ----------
    rig : RigParameters or CalibratedRig
    scenario : Scenario
    seed : int
        Seeds the sensor noise only: the same seed gives the same trace bit for bit.
    tables : Tables, optional
        Controller lookup tables; default the CalibratedRig's, or the rig's calibrated ones.

    Returns
    -------
    pandas.DataFrame
        Columns of :data:`hilqual.rig.engine.TRACE_COLUMNS` (SI, unit suffixes), then the
        environment's signals prefixed ``env_``.

    Examples
    --------
    Half a second of port A held at 0.1 normalized speed (31.4 rad/s) on the thesis rig:

    >>> from hilqual.rig import PortSetup, Scenario, load_rig, simulate
    >>> trace = simulate(load_rig(), Scenario(0.5, port_a=PortSetup("speed", 31.4)), seed=0)
    >>> len(trace), trace.columns[0]
    (500, 'time_s')
    >>> bool(abs(trace["speed_meas_a_rad_s"].iloc[-100:].mean() - 31.4) < 1.0)
    True
    """
    if isinstance(rig, CalibratedRig):
        rig, tables = rig.rig, rig.tables if tables is None else tables
    if tables is None:
        tables = calibrated_tables(rig)
    return run_scenario(rig, scenario, tables=tables, seed=seed)
