"""hilqual: experiment and qualification harness for hydraulic Hardware-in-the-Loop emulators.

The simulated rig is a digital twin of the 2005 Georgia Tech motor-pair HIL rig
(Driscoll, *The Design and Qualification of a Hydraulic Hardware-in-the-Loop
Simulator*, M.S. thesis, Georgia Tech, 2005).

The entry points, by what they do (each is imported when first used: ``import hilqual``
compiles and calibrates nothing):

The rig
    load_rig, simulate, Scenario, PortSetup -- a rig file, and a scenario run on it
    (:mod:`hilqual.rig`)
The catalogue
    load_catalogue, load_experiment -- experiments validated into SI (:mod:`hilqual.catalogue`)
One run
    run_experiment -- an experiment on a rig at a seed: trace, metrics, health (H1)
    measure -- an experiment's metrics of any trace, simulated or recorded
A run of the suite
    run_session, SessionOptions -- validate, run, judge, record, write (``hilqual run-suite``)
Errors
    HilqualError and its subclasses (:mod:`hilqual.errors`): input errors exit 2
"""

from __future__ import annotations

import importlib

from hilqual import errors
from hilqual.errors import *  # noqa: F401,F403  (the exception classes, errors.__all__)

__version__ = "0.1.0"

#: entry point -> the module that defines it
_ENTRY_POINTS = {
    "load_rig": "hilqual.rig", "simulate": "hilqual.rig", "Scenario": "hilqual.rig",
    "PortSetup": "hilqual.rig",
    "load_catalogue": "hilqual.catalogue.loader", "load_experiment": "hilqual.catalogue.loader",
    "run_experiment": "hilqual.suite.runner", "measure": "hilqual.qualify.measure",
    "run_session": "hilqual.suite.session", "SessionOptions": "hilqual.suite.session",
}

__all__ = ["__version__", *_ENTRY_POINTS, *errors.__all__]


def __getattr__(name: str):
    """An entry point, imported from its module at first use (PEP 562)."""
    if name in _ENTRY_POINTS:
        value = getattr(importlib.import_module(_ENTRY_POINTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'hilqual' has no attribute {name!r}")
