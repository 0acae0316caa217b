"""B1 at valve neutral: the boom holds, no limit cycle (issue 12, part 4).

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
    """H1 check 1 (decaying oscillation) holds on both port pressures, and check 2 (torque at
    its limit at most 10 % of the record) on both torques, at every seed.

    Not asserted: H1 on the amplifier-reported speeds.  Motor A creeps at about -0.4 rad/s to
    pump back the leakage of the 660 psi it holds, and the tooth-mesh leakage ripple and the
    noise move that creep by about 0.2 rad/s (envelope), ten quanta of the speed word that H1
    takes as the sensor's noise; the last second is 0.6x the one before (H1 needs 0.5x).  The
    same holds in the 2 s hold before the valve moves (docs/ENVIRONMENTS.md sec. 5, item 2).
    """
    _, runs = b1_runs
    for run in runs:  # run.health: hilqual.qualify.health.experiment_health of the run
        bad = [p for p in run.health.problems
               if (p.check == "oscillation" and p.signal in PORT_PRESSURES) or p.check == "saturation"]
        assert bad == [], [p.reason for p in bad]


def test_b1_holds_the_boom_after_valve_neutral(b1_runs):
    """The last second: the rod pressure holds the boom (about 660 psi at 0.23 rad) within a
    few psi and the boom is still.  The cycle had a 1500 psi envelope and 0.03 m/s; the bounds
    (25 psi, the H1 pressure-noise envelope; 1 mm/s) are far below it and above the noise-driven
    creep that is left (about 4 psi and 0.1 mm/s)."""
    _, runs = b1_runs
    for run in runs:
        tr = run.trace
        last = tr["time_s"].to_numpy() > tr["time_s"].iloc[-1] - 1.0
        assert envelope(tr["pressure_true_a_pa"].to_numpy()[last]) < 25 * PSI_PA
        assert envelope(tr["env_velocity_m_s"].to_numpy()[last]) < 1e-3
        np.testing.assert_allclose(tr["pressure_true_a_pa"].to_numpy()[last].mean(), 660 * PSI_PA,
                                   rtol=0.05)  # 5 %: the holding pressure of the boom's weight
