"""The servo-valve load simulator of Ramden et al. as a second rig type (thesis ch. II, Fig. 5).

Per work port of the valve under test two high-performance servo valves -- one from a
supply into the port, one from the port to tank -- control the port's pressure or flow; the
valve under test, its pump, the hoses, the oil, the pressure transducers and the
environments are the motor rig's.  The same catalogue runs on it
(``hilqual run-suite --rig servo-valve-ramden``, adapter :mod:`hilqual.adapters.servovalve`).

Layers: :mod:`.params` (the rig file), :mod:`.physics` (pure
functions), :mod:`.plant` and :mod:`.controllers` (compiled dynamics), :mod:`.engine` (the
fixed-step loop), :mod:`.simulate` (this API).
"""

from hilqual._jit_cache import configure_jit_cache

configure_jit_cache()  # before any compiled function is defined

from hilqual.servovalve.params import (  # noqa: E402
    RIG_TYPE,
    SERVO_SCHEMA,
    ServoRig,
    is_servo_rig_file,
    load_servo_rig,
)
from hilqual.servovalve.engine import TRACE_COLUMNS  # noqa: E402
from hilqual.servovalve.simulate import NotEmulated, simulate  # noqa: E402

__all__ = ["ServoRig", "SERVO_SCHEMA", "RIG_TYPE", "load_servo_rig", "is_servo_rig_file",
           "simulate", "NotEmulated", "TRACE_COLUMNS"]
