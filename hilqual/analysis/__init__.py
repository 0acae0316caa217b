"""Linear analysis of the running twin: its modes, their damping and its loops' margins.

- :func:`linearize`: the closed loop at an operating point taken from a simulation, a
  numerical Jacobian of the compiled step the engine runs -> :class:`LinearModel` (the lifted
  system over one amplifier period; ``state_space()`` gives a discrete ``control.StateSpace``);
- :func:`modes`: each mode's frequency, damping ratio and dominant states (participation
  factors); :func:`motor_hose_mode` picks a port's motor-hose mode;
- :func:`loop_margins`: gain, phase and delay margins of each loop broken at its command, and
  the loop-gain range that keeps it stable; :func:`bandwidth_90deg_hz` from a reference;
- :func:`window_models`: models at several instants of a window (the gear ripple and the
  stick-slip make one instant a snapshot);
- :func:`sensitivities`: d(zeta)/d(ln p) and d(f)/d(ln p) of the motor-hose modes for every
  numeric rig (and environment) parameter, ranked; :func:`what_ifs`: the mode with one effect
  of the loop removed at a time;
- ``hilqual linearize ID`` (:mod:`hilqual.cli.linearize`); :func:`pole_map` for the report.
"""

from hilqual.analysis.ensemble import window_models
from hilqual.analysis.linearize import LOOPS, LinearModel, OperatingPoint, linearize, model_at, operating_point
from hilqual.analysis.margins import bandwidth_90deg_hz, loop_margins
from hilqual.analysis.modes import modes, motor_hose_mode
from hilqual.analysis.plots import pole_map
from hilqual.analysis.sensitivity import sensitivities
from hilqual.analysis.whatif import what_ifs

__all__ = ["linearize", "operating_point", "model_at", "LinearModel", "OperatingPoint", "LOOPS", "modes",
           "motor_hose_mode", "loop_margins", "bandwidth_90deg_hz", "window_models", "sensitivities",
           "what_ifs", "pole_map"]
