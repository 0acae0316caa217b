"""The twin in one call: a rig with its calibrated controller tables, and ``simulate``.

:class:`CalibratedRig` is the value the rig and its tables travel as (tables made once by
:mod:`hilqual.rig.calibration`, by the rig's hash); :func:`simulate` runs a scenario on it --
or on a bare rig file, whose tables are then read from the disk cache or calibrated.  This
module is the only one that knows both the engine's run (:mod:`hilqual.rig.simulate`) and the
calibration, which itself runs the engine: no import cycle.
"""

from __future__ import annotations

from typing import NamedTuple

import pandas as pd

from hilqual.rig.calibration import calibrated_tables
from hilqual.rig.controllers import Tables
from hilqual.rig.params import RigParameters
from hilqual.rig.simulate import Scenario, run_scenario

__all__ = ["CalibratedRig", "calibrated", "simulate"]


class CalibratedRig(NamedTuple):
    """A rig file's values and the controller tables calibrated on them."""

    rig: RigParameters
    tables: Tables


def calibrated(rig: RigParameters) -> CalibratedRig:
    """The rig with its calibrated tables (the disk cache, or calibration runs)."""
    return CalibratedRig(rig, calibrated_tables(rig))


def simulate(rig: RigParameters | CalibratedRig, scenario: Scenario, seed: int = 0,
             tables: Tables | None = None) -> pd.DataFrame:
    """Run the simulated rig and return its 1 kHz trace (:func:`hilqual.rig.simulate.run_scenario`).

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
    """
    if isinstance(rig, CalibratedRig):
        rig, tables = rig.rig, rig.tables if tables is None else tables
    if tables is None:
        tables = calibrated_tables(rig)
    return run_scenario(rig, scenario, tables=tables, seed=seed)
