"""Linear analysis of the running twin (issue "The twin's missing damping", parts 1-3).

- :func:`linearize`: the closed loop at an operating point taken from a simulation, a
  numerical Jacobian of the compiled step the engine runs -> :class:`LinearModel`
  (a discrete ``control.StateSpace`` over one amplifier period);
- :func:`modes`: each mode's frequency, damping ratio and dominant states (participation
  factors); :func:`motor_hose_mode` picks a port's motor-hose mode;
- :func:`loop_margins`: gain, phase and delay margins of each loop broken at its command;
  :func:`bandwidth_90deg_hz`: the model's -90 deg bandwidth from a reference to an output;
- :func:`sensitivities`: d(zeta)/d(log p) and d(f)/d(log p) of the motor-hose modes for every
  numeric rig (and environment) parameter, ranked.
"""

from hilqual.analysis.linearize import LOOPS, LinearModel, OperatingPoint, linearize, model_at, operating_point

__all__ = ["linearize", "operating_point", "model_at", "LinearModel", "OperatingPoint", "LOOPS"]
