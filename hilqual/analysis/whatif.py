"""Where the damping goes: the motor-hose mode with one effect of the loop removed at a time.

Each what-if re-runs the scenario to the operating time with a changed rig or changed
controller tables (the tables calibrated on the nominal rig, changed only where the what-if
says) and summarises the port's motor-hose mode over the window
(:func:`hilqual.analysis.ensemble.motor_hose_summary`).  Nothing here changes the twin: the
what-ifs are questions to the linear analysis, not fixes.

- ``no_amplifier_latency``: the 4 ms command and 4 ms speed latencies of the amplifier set to
  0 (its 4 ms clock kept; thesis p. 57);
- ``no_loop_delay``: also the clock at the controller step and the encoder sampled at once;
- ``no_derivative_filter``: the 40 Hz first-order filter of the pressure error (p. 35) at
  400 Hz, a tenth of a step's lag;
- ``lookup_without_speed``: the look-up's torque map read at the operating speed whatever the
  measured speed (Fig. 20: "an adjustment based on ... flow rate"), its speed slope removed;
- ``no_stribeck``: breakaway friction equal to Coulomb friction (no fall with speed);
- ``double_d_gain`` / ``no_d_gain``: the pressure D gain of the design in use doubled / 0;
- ``hand_estimate``: the loop as a hand estimate draws it: no delay, no filter, no speed
  input to the look-up, no Stribeck fall.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from hilqual.analysis.ensemble import SAMPLES, WINDOW_S, MotorHoseSummary, motor_hose_summary, window_models
from hilqual.rig.controllers import Tables, lookup_torque
from hilqual.rig.params import RigParameters
from hilqual.rig.plant import W_A, W_B

__all__ = ["WhatIf", "WHAT_IFS", "speed_free_tables", "what_ifs"]

_D_GAIN = {"P1": "p1_kd", "P2": "p2_kd", "P3": "p3_kd"}


@dataclass(frozen=True)
class WhatIf:
    """A question to the analysis: rig values to change, and/or a change of the tables."""

    name: str
    overrides: Callable[[RigParameters, object], dict]  # (rig, scenario) -> {dotted key: quantity}
    tables: Callable[[Tables, float], Tables] | None = None  # (tables, operating speed [rad/s]) -> tables


def speed_free_tables(tables: Tables, speed: float) -> Tables:
    """The look-up as it reads at ``speed`` [rad/s] (its line-loss floor included), for every
    measured speed: the same torque at the grid pressures, no speed slope."""
    torque = tables.torque
    at_speed = np.array([[lookup_torque(tables, p, speed, t) for p in tables.pressure_grid]
                         for t in tables.temperature_grid])
    return tables._replace(torque=np.repeat(at_speed[:, None, :], torque.shape[1], axis=1),
                           floor_pressure=np.zeros_like(tables.floor_pressure))


def _no_latency(rig, scenario):
    return {"amplifier.command_latency": "0 s", "amplifier.speed_latency": "0 s"}


def _no_delay(rig, scenario):
    return {**_no_latency(rig, scenario), "amplifier.clock_period": f"{rig['timing.controller_step']!r} s",
            "amplifier.speed_sample_offset": "0 s"}


def _no_filter(rig, scenario):
    return {"pressure_controller.derivative_cutoff": "400 Hz"}


def _no_stribeck(rig, scenario):
    return {"gear_motor.breakaway_ratio": "1.001"}  # the schema's bound is > 1


def _d_gain(factor):
    def overrides(rig, scenario):
        key = f"pressure_controller.{_D_GAIN[scenario.pressure_design]}"
        return {key: f"{rig[key] * factor!r} N*m*s/Pa"}
    return overrides


def _hand(rig, scenario):
    return {**_no_delay(rig, scenario), **_no_filter(rig, scenario), **_no_stribeck(rig, scenario)}


WHAT_IFS = (
    WhatIf("nominal", lambda rig, scenario: {}),
    WhatIf("no_amplifier_latency", _no_latency),
    WhatIf("no_loop_delay", _no_delay),
    WhatIf("no_derivative_filter", _no_filter),
    WhatIf("lookup_without_speed", lambda rig, scenario: {}, speed_free_tables),
    WhatIf("no_stribeck", _no_stribeck),
    WhatIf("double_d_gain", _d_gain(2.0)),
    WhatIf("no_d_gain", _d_gain(0.0)),
    WhatIf("hand_estimate", _hand, speed_free_tables),
)


def what_ifs(rig: RigParameters, scenario, at: float, port: str, *, tables: Tables, seed: int = 0,
             window_s: float = WINDOW_S, samples: int = SAMPLES,
             questions=WHAT_IFS) -> dict[str, MotorHoseSummary]:
    """The port's motor-hose mode under each what-if (see the module docstring)."""
    nominal = window_models(rig, scenario, at, window_s=window_s, samples=samples, tables=tables, seed=seed)
    speed = float(nominal.points[-1].state.x[W_A if port == "a" else W_B])  # the operating speed
    result = {}
    for question in questions:
        overrides = question.overrides(rig, scenario)
        changed = rig.with_overrides(overrides) if overrides else rig
        changed_tables = question.tables(tables, speed) if question.tables else tables
        window = window_models(changed, scenario, at, window_s=window_s, samples=samples, tables=changed_tables,
                               seed=seed)
        result[question.name] = motor_hose_summary(window.models, port)
    return result
