"""Regression floors on the damping the linear analysis found.

Before the Stribeck speed was tied to the low-speed threshold (rig file, gear_motor.
stribeck_speed), the falling friction curve at the creep speed of a shaft holding the boom at
valve neutral made B1's speed loop conditionally stable (unstable 4.6 dB below its gain) and its
motor-hose mode had zeta 0.12.  Floors, with their reasons:

- B1 at 1.9 s (boom held, valve neutral): motor-hose zeta >= 0.15 (0.18 now, 0.12 before) and
  the speed loop stable down to at least 9 dB below its gain (a torque limit lowers the loop's
  gain; 4.6 dB with the Stribeck slope at the creep speed).  How far below depends on the shaft
  angle the hold sits at, through the gear unit's angle-dependent terms: 10.6-12.6 dB over the
  initial angles 0, pi/2, pi, 3 pi/2; 12.1-19.3 dB with the once-per-revolution leakage off;
- Z2 before its first step (300 psi at zero flow): motor-hose zeta >= 0.45 in the window
  median (0.66 now, 0.63 before; the low end of the window 0.46).
"""

import math

from analysis_helpers import catalogue_scenario

from hilqual.analysis.ensemble import motor_hose_summary, window_margins, window_models
from hilqual.rig import calibrated_tables

SAMPLES = 8  # instants over the 0.1 s window before the time, as ``hilqual linearize`` takes


def _window(rig, experiment_id, at):
    experiment, scenario = catalogue_scenario(experiment_id, rig)
    return window_models(rig, scenario, at, samples=SAMPLES, tables=calibrated_tables(rig),
                         seed=int(experiment.seed))


def test_boom_hold_at_valve_neutral_is_damped_and_not_conditionally_stable(rig):
    window = _window(rig, "B1-boom-lowering", 1.9)
    summary = motor_hose_summary(window.models, "a")
    assert summary.median_damping_ratio >= 0.15, summary
    low, _ = window_margins(window.points)["speed_a"].stable_gain  # loop-gain factors
    assert 20.0 * math.log10(low) <= -9.0, low


def test_zero_flow_pressure_hold_has_a_damped_motor_hose_mode(rig):
    window = _window(rig, "Z2-pressure-steps-zero-flow", 1.98)
    summary = motor_hose_summary(window.models, "a")
    assert summary.median_damping_ratio >= 0.45, summary
