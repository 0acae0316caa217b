"""A new rig type is one place: a :class:`RigType` registered with ``register_rig_type``.

The example rig is an ideal first-order speed servo (``first-order:TAU_MS``): each port in
speed mode follows its reference through ``w' = (w_ref - w) / tau``, with nothing else
(no pressure, no noise).  Registered, it is a ``--rig`` value like any other: make_adapter
makes it, and the suite's runner measures S3's speed step on it, whose settling and delay
have known answers: ln(20) * tau for the ±5 % band, and the first 1 ms sample for the delay.
"""

import math

import numpy as np
import pandas as pd
import pytest

from hilqual.adapters.base import AdapterBase, command_profile
from hilqual.adapters.select import RIG_TYPES, RigType, make_adapter, register_rig_type
from hilqual.catalogue.loader import load_experiment
from hilqual.paths import DEFAULT_CATALOGUE
from hilqual.rig import load_rig
from hilqual.suite.runner import run_experiment

PREFIX = "first-order:"


class FirstOrderServo(AdapterBase):
    """Each speed-mode port follows its reference with time constant ``tau`` [s]."""

    kind = "first_order"
    draws_noise = False
    stateless = True

    def __init__(self, tau: float):
        self.tau = tau
        self._harness = load_rig()  # the harness side: controller step, sensor ranges

    @property
    def parameters(self):
        return self._harness

    def describe(self) -> dict:
        return {"kind": self.kind, "name": f"first-order servo, tau {self.tau * 1e3:g} ms",
                "description": "an ideal first-order speed servo", "file": "", "sha256": ""}

    def sensor_full_scale(self) -> dict[str, float]:
        return {}

    def run(self, experiment_id: str, scenario, seed: int) -> pd.DataFrame:
        dt = float(self._harness["timing.controller_step"])
        profile = command_profile(scenario, dt, 0.0)
        columns = {"time_s": profile.time_s}
        decay = math.exp(-dt / self.tau)
        for port, mode in profile.modes.items():
            if mode != "speed":
                continue
            ref = profile.references[port]
            speed = np.empty_like(ref)
            w = ref[0]
            for k, r in enumerate(ref):  # the exact discrete first-order lag, one step late
                speed[k] = w
                w = r + (w - r) * decay
            columns[f"ref_speed_{port}_rad_s"] = ref
            columns[f"speed_meas_{port}_rad_s"] = speed
        trace = pd.DataFrame(columns)
        trace.attrs["experiment"] = experiment_id
        return trace


@pytest.fixture
def first_order_type():
    before = list(RIG_TYPES)
    # the one place a new rig type is added:
    register_rig_type(RigType(
        "first-order", claims=lambda text: text.startswith(PREFIX),
        make=lambda text, **_: FirstOrderServo(float(text[len(PREFIX):]) * 1e-3)))
    yield
    RIG_TYPES[:] = before


def test_a_registered_rig_type_is_a_rig_value_like_any_other(first_order_type):
    adapter = make_adapter(f"{PREFIX}10")
    assert isinstance(adapter, FirstOrderServo) and adapter.tau == pytest.approx(0.010)
    assert type(make_adapter(None)).__name__ == "TwinAdapter"  # the others unchanged


def test_s3_on_the_new_rig_type_measures_the_known_answers(first_order_type):
    experiment = load_experiment(DEFAULT_CATALOGUE / "S3-speed-step.toml")
    run = run_experiment(experiment, make_adapter(f"{PREFIX}10"), seed=0)
    assert run.metrics["settling_time_s"].value == pytest.approx(0.010 * math.log(20), abs=1e-3)
    assert run.metrics["delay_s"].value == pytest.approx(0.001, abs=1e-9)
    assert run.quiet is None  # it cannot run quiet: H1 reads its record
