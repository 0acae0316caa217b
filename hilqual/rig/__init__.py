"""The simulated rig: a digital twin of the 2005 Georgia Tech motor-pair HIL rig.

Load a rig file, say what each port does, run, get the trace::

    rig = load_rig()                       # reference_data/rigs/gatech-2005.toml
    trace = simulate(rig, Scenario(duration_s=2.0, port_a=PortSetup("speed", 31.4)))

Layers: :mod:`~hilqual.rig.physics` (pure functions),
:mod:`~hilqual.rig.plant` and :mod:`~hilqual.rig.controllers` (compiled dynamics),
:mod:`~hilqual.rig.engine` (the fixed-step loop), :mod:`~hilqual.rig.scenario` (a scenario made
ready for the loop and run), :mod:`~hilqual.rig.calibration` (lookup tables from calibration
runs), :mod:`~hilqual.rig.twin` (a rig with its tables: :func:`simulate`).
"""

from hilqual._jit_cache import configure_jit_cache

configure_jit_cache()  # before any compiled function of the rig is defined

from hilqual.rig.engine import TRACE_COLUMNS  # noqa: E402
from hilqual.rig.params import RIG_SCHEMA, RigParameters, default_rig_path, load_rig  # noqa: E402
from hilqual.rig.calibration import calibrated_tables  # noqa: E402
from hilqual.rig.scenario import PortSetup, Scenario  # noqa: E402
from hilqual.rig.twin import CalibratedRig, calibrated, simulate  # noqa: E402

__all__ = ["load_rig", "RigParameters", "RIG_SCHEMA", "default_rig_path", "simulate", "Scenario",
           "PortSetup", "TRACE_COLUMNS", "calibrated_tables", "calibrated", "CalibratedRig"]
