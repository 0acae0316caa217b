"""Speed of ``hilqual size --experiment``'s ideal-actuator run (hilqual.sizing.ideal).

Prints ``name: value`` lines (best of several runs, after one warm-up that loads the
compiled code)::

    python benchmarks/bench_sizing.py

``ideal_run_real_time_factor_b4``: simulated seconds per wall second of the 12 s B4 boom
cycles (the valve, two chambers and the boom at 1 ms with 0.25 ms sub-steps);
``size_given_values_ms``: the ch. VI checks and the optima for the bundled catalogue.
"""

from __future__ import annotations

import time

import numpy as np

from hilqual.catalogue.loader import load_catalogue
from hilqual.rig import load_rig
from hilqual.sizing.catalogue import load_gear_motors, load_servo_motors
from hilqual.sizing.check import SizingInputs, size
from hilqual.sizing.ideal import physical_environment, requirements_of, simulate_ideal
from hilqual.suite.session import DEFAULT_CATALOGUE


def _best_s(fun, repeats=5):
    fun()
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fun()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    experiment = load_catalogue(DEFAULT_CATALOGUE).get("B4-boom-cycles-increasing-velocity")
    rig = load_rig(experiment.rig_path)
    env = physical_environment(experiment.environment.kind, experiment.environment.parameters, rig)
    dt = rig["timing.controller_step"]
    command = experiment.valve.command.sample(np.arange(int(round(experiment.duration / dt))) * dt)
    run_s = _best_s(lambda: requirements_of(simulate_ideal(env, command, rig)))
    print(f"ideal_run_real_time_factor_b4: {experiment.duration / run_s:.0f}")
    servos, gears = load_servo_motors(), load_gear_motors()
    inputs = SizingInputs(4.7e-4, 1.17e7, 1.3e-3, 4.7, 2.05e-3, 5e-4, 11.0, 23.1)
    print(f"size_given_values_ms: {1e3 * _best_s(lambda: size(inputs, servos, gears), 50):.3f}")


if __name__ == "__main__":
    main()
