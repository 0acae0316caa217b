"""B1 at valve neutral: the boom holds, no limit cycle.

Before the hose kept its vapour void (hilqual.rig.plant.hose_rates), B1 fell into a 7 Hz
0 <-> 3000 psi cycle once the valve returned to neutral at 4 s: each hose parted at the floor,
the clamp took the drained oil from nowhere, and the column rebounded at once, every cycle
(docs/ENVIRONMENTS.md sec. 5).  Judged here with requirement H1's own checks
(hilqual.qualify.health.experiment_health, as run_experiment applies it to the catalogue's
B1), at seeds 0-2.  H1's speed check still fails on B1: see the note in the test below.
"""

import numpy as np
import pytest

from hilqual.catalogue.loader import load_experiment
from hilqual.metrics.health import envelope
from hilqual.rig import load_rig
from hilqual.suite.runner import run_experiment
from hilqual.suite.session import DEFAULT_CATALOGUE
from hilqual.units import PSI_PA

PORT_PRESSURES = ("pressure_a_pa", "pressure_b_pa")


@pytest.fixture(scope="module")
def b1_runs():
    experiment = load_experiment(DEFAULT_CATALOGUE / "B1-boom-lowering.toml")
    rig = load_rig()
    return experiment, [run_experiment(experiment, rig, seed=seed) for seed in (0, 1, 2)]


def test_b1_port_pressures_decay_after_valve_neutral(b1_runs):
    """H1 check 1 (no limit cycle, on the quiet re-run; the record within 3 % of full scale)
    holds on both port pressures and both speeds, and check 2 (torque at its limit at most
    10 % of the record) on both torques, at every seed.  Motor A creeps at about -0.4 rad/s to
    pump back the leakage of the 660 psi it holds; in the noisy record the tooth-mesh leakage
    ripple and the noise move that creep by about 0.2 rad/s, which the quiet re-run shows to be
    no limit cycle (docs/ENVIRONMENTS.md sec. 5, item 2)."""
    _, runs = b1_runs
    for run in runs:  # run.health: the record's H1 with its quiet re-run's limit-cycle check
        assert run.quiet is not None
        bad = [p for p in run.health.problems
               if p.check in ("limit_cycle", "oscillation", "saturation")]
        assert bad == [], [p.reason for p in bad]


def test_b1_holds_the_boom_after_valve_neutral(b1_runs):
    """The last second: the rod pressure holds the boom (about 660 psi at 0.23 rad) within a
    few psi and the boom is still.  The cycle had a 1500 psi envelope and 0.03 m/s; the bounds
    (25 psi, the sensor-noise envelope H1's first version used; 1 mm/s) are far below it and above the noise-driven
    creep that is left (about 4 psi and 0.1 mm/s)."""
    _, runs = b1_runs
    for run in runs:
        tr = run.trace
        t = tr["time_s"].to_numpy()
        last = t > t[-1] - 1.0
        assert envelope(t[last], tr["pressure_true_a_pa"].to_numpy()[last]) < 25 * PSI_PA
        assert envelope(t[last], tr["env_velocity_m_s"].to_numpy()[last]) < 1e-3
        np.testing.assert_allclose(tr["pressure_true_a_pa"].to_numpy()[last].mean(), 660 * PSI_PA,
                                   rtol=0.05)  # 5 %: the holding pressure of the boom's weight
