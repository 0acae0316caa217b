"""build_scenario samples each frozen signal spec once per grid: the arrays are its samples,
new each call (one scenario's changed array is not another's)."""

from __future__ import annotations

import numpy as np

from hilqual.catalogue.loader import load_experiment
from hilqual.catalogue.scenario import build_scenario
from hilqual.paths import DEFAULT_CATALOGUE
from hilqual.rig import load_rig


def _arrays(scenario):
    return [scenario.port_a.reference, scenario.port_b.reference, scenario.valve_command,
            scenario.pulse_compensation]


def test_again_the_same_samples_in_new_arrays():
    rig = load_rig()
    for name in ("Z4-pulse-compensation", "S1-speed-chirp", "P5-pressure-staircase-flow"):
        experiment = load_experiment(DEFAULT_CATALOGUE / f"{name}.toml")
        first, second = build_scenario(experiment, rig), build_scenario(experiment, rig)
        dt = rig["timing.controller_step"]
        n = int(round(experiment.duration / dt))
        direct = {"valve": experiment.valve.command.sample(np.arange(n) * dt)}
        np.testing.assert_array_equal(first.valve_command, direct["valve"])
        for a, b in zip(_arrays(first), _arrays(second)):
            if isinstance(a, np.ndarray):
                assert a is not b and a.tobytes() == b.tobytes() and a.flags.writeable
                a[:] = -1.0
        again = build_scenario(experiment, rig)
        np.testing.assert_array_equal(again.valve_command, direct["valve"])


def test_another_grid_is_sampled_anew():
    rig = load_rig()
    coarse = rig.with_overrides({"timing.controller_step": "2 ms", "timing.plant_substep": "2 ms",
                                 "amplifier.speed_sample_offset": "2 ms"})
    experiment = load_experiment(DEFAULT_CATALOGUE / "S1-speed-chirp.toml")
    fine, wide = build_scenario(experiment, rig), build_scenario(experiment, coarse)
    assert len(wide.port_a.reference) == len(fine.port_a.reference) // 2
    np.testing.assert_array_equal(wide.port_a.reference, fine.port_a.reference[::2])
