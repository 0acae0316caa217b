"""The envelope map: its grid's closed forms, spec validation, and -- the must-show -- points
deep inside each region getting the verdict of their region."""

import json
import math

import numpy as np
import pytest

from hilqual.cli import main
from hilqual.envelope import load_envelope_spec
from hilqual.envelope.run import BEYOND, NEITHER, better_choice, run_envelope
from hilqual.envelope.spec import (
    friction_for_damping,
    load_pressure,
    mass_for_frequency,
    oil_stiffness,
    valve_command_for_flow,
)
from hilqual.environments.dispatch import make_environment_on_rig
from hilqual.environments.feasibility import emulation_figures
from hilqual.errors import InputError
from hilqual.paths import DEFAULT_CATALOGUE
from hilqual.rig import load_rig
from hilqual.units import gpm_to_m3_s

SPEC = DEFAULT_CATALOGUE / "envelope" / "cylinder-envelope.toml"
TEMPLATE = DEFAULT_CATALOGUE / "envelope" / "Q2-envelope-cylinder.toml"
LPM = 1 / 6e4  # [m^3/s]
CYLINDER = "infinite_cylinder_pressure_to_flow"


def _spec(tmp_path, **changes):
    text = SPEC.read_text()
    for key, value in changes.items():
        lines = [line for line in text.splitlines() if not line.startswith(f"{key} =")]
        text = "\n".join(lines[:3] + [f"{key} = {value}"] + lines[3:])
    text = text.replace('experiment = "Q2-envelope-cylinder.toml"', f'experiment = "{TEMPLATE}"')
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


def test_mass_for_frequency_is_the_oil_column_of_feasibility():
    rig = load_rig()
    env = make_environment_on_rig(CYLINDER, None, rig)
    k = oil_stiffness(env.area_rod_m2, env.values["area_cap"], rig["hose.bulk_modulus"],
                      rig["hose.volume"])
    for f in (1.0, 12.0, 50.0):
        mass = mass_for_frequency(f, k)
        built = make_environment_on_rig(CYLINDER, {"mass": f"{mass!r} kg"}, rig)
        np.testing.assert_allclose(emulation_figures(built, rig)["oil_column_frequency_hz"], f,
                                   rtol=1e-9)
    # C3's 30,000 lb and C4's 1,000 lb (in the thesis's per-normalized units) at 2.1 and 12 Hz
    c3 = make_environment_on_rig(CYLINDER, {"mass": "30000 lbf*s/normalized"}, rig)
    np.testing.assert_allclose(emulation_figures(c3, rig)["oil_column_frequency_hz"], 2.1, atol=0.05)
    mass = 1e4
    zeta = friction_for_damping(0.1, k, mass) / (2 * math.sqrt(k * mass))
    np.testing.assert_allclose(zeta, 0.1, rtol=1e-12)
    np.testing.assert_allclose(load_pressure(1e5, 2e-4, 2e-3), 1e5 * 2e-4 / 4e-6, rtol=1e-12)


def test_valve_command_for_flow_known_answers():
    valve = load_rig().section("valve")
    np.testing.assert_allclose(valve_command_for_flow(0.0, valve), 5.5)          # R14: flow starts at 5.5
    np.testing.assert_allclose(valve_command_for_flow(valve["nominal_flow"], valve), 3.0)
    # the thesis's operating point: 4.7 V meters about 2.1 GPM (P4, P5)
    np.testing.assert_allclose(valve_command_for_flow(gpm_to_m3_s(2.1), valve), 4.7, atol=0.02)


@pytest.mark.parametrize("change, key, problem", [
    ({"natural_frequency": '["0 Hz"]'}, "natural_frequency", "> 0 Hz"),
    ({"mean_flow": '["2 bar"]'}, "mean_flow", "dimension"),
    ({"damping_ratio": "0"}, "damping_ratio", "greater than 0"),
    ({"seeds": "[1, 1]"}, "seeds", "distinct"),
    ({"colour": '"red"'}, "colour", "Extra inputs"),
])
def test_bad_specs_name_the_key(tmp_path, change, key, problem):
    path = _spec(tmp_path, **change)
    with pytest.raises(InputError, match=problem) as info:
        load_envelope_spec(path)
    assert info.value.key == key and info.value.file == str(path)
    assert main(["envelope", str(path), "--out", str(tmp_path / "out")]) == 2
    assert not (tmp_path / "out").exists()


def test_valve_times_in_order(tmp_path):
    path = _spec(tmp_path)
    path.write_text(path.read_text().replace('step_on = "5 s"', 'step_on = "2 s"'))
    with pytest.raises(InputError, match="ramp_stop <= step_on") as info:
        load_envelope_spec(path)
    assert info.value.key == "valve"


@pytest.fixture(scope="module")
def regions(tmp_path_factory):
    """A small map, seed 0: a point deep inside each region of the full map."""
    tmp = tmp_path_factory.mktemp("envelope")
    path = _spec(tmp, natural_frequency='["1 Hz", "5 Hz", "17 Hz", "50 Hz"]',
                 mean_flow='["0 L/min", "2 L/min", "15 L/min", "20 L/min"]', seeds="[0]")
    summary = run_envelope(load_envelope_spec(path), tmp / "out", jobs=1)
    return summary, tmp / "out"


def _point(summary, f, q):
    return next(p for p in summary["points"] if math.isclose(p["natural_frequency_hz"], f)
                and math.isclose(p["mean_flow_l_min"], q, abs_tol=1e-9))


def test_a_point_deep_inside_each_region(regions):
    """Must-show: the verdict of a point deep inside each region of the map (H1 and tracking
    NRMSE unless named), and the rule the verdict comes from."""
    summary, _ = regions
    motor, servo = "gatech-2005", "servo-valve-ramden"
    # the servo-valve rig's region: a moderate oil-column mode at a small steady flow
    inside = _point(summary, 5.0, 2.0)
    assert inside["rigs"][servo]["qualifies"] and inside["better"]["qualifies"] == servo
    # the motor rig qualifies here too (H1 on its quiet re-run: no limit cycle), with a
    # larger tracking error, so the servo-valve rig is the better choice
    assert inside["rigs"][motor]["qualifies"] and inside["rigs"][motor]["health"] == "pass"
    assert inside["rigs"][servo]["tracking_nrmse_pct"] < inside["rigs"][motor]["tracking_nrmse_pct"]
    # at a mode above the motor rig's 12 Hz speed bandwidth and a small flow, only the
    # servo-valve rig qualifies: the motor rig's loop limit-cycles (its quiet re-run)
    above = _point(summary, 17.0, 2.0)
    assert above["better"]["qualifies"] == servo and above["rigs"][motor]["health"] == "fail"
    assert any("limit_cycle" in reason for reason in above["rigs"][motor]["reasons"])
    # beyond both rigs' bandwidth: a 50 Hz mode
    fast = _point(summary, 50.0, 0.0)
    assert fast["better"]["qualifies"] == NEITHER
    assert all(fast["rigs"][r]["tracking_nrmse_pct"] > 5.0 for r in (motor, servo))
    # beyond the bench: a heavy, damped mass driven at 20 l/min asks more than 2500 psi
    heavy = _point(summary, 1.0, 20.0)
    assert heavy["load_pressure_psi"] > 2500 and heavy["better"]["qualifies"] == BEYOND
    # tracking alone: at a fast mode and a large flow the motors track better than the valves
    assert _point(summary, 17.0, 15.0)["better"]["tracking"] == motor
    # K2's offset in pressures: at zero flow the valves' pressures drift far from the
    # cylinder's behind an ideal actuator; the motors' stay close
    still = _point(summary, 5.0, 0.0)["rigs"]
    assert still[servo]["pressure_nrmse_pct"] > 5 * still[motor]["pressure_nrmse_pct"]
    assert still[servo]["pressure_nrmse_pct"] > 50.0


def test_summary_and_page(regions):
    summary, out = regions
    written = json.loads((out / "summary.json").read_text())
    assert written["schema"] == 1 and written["runs"] == 4 * 4 * 2
    assert len(written["maps"]["qualifies"]["servo-valve-ramden"]) == 4
    assert all(len(row) == 4 for row in written["better"]["qualifies"])
    from hilqual.envelope.report import render_envelope_html

    page = render_envelope_html(out).read_text()
    assert page.count("<img") == 3 + 2 * 2 and "better choice" in page and "<script" not in page


def test_better_choice_rules():
    def verdict(ok, nrmse, beyond=False):
        return {"qualifies": ok, "tracking_nrmse_pct": nrmse, "beyond_bench": beyond}

    assert better_choice({"a": verdict(True, 2.0), "b": verdict(True, 1.0)}) == "b"
    assert better_choice({"a": verdict(True, 2.0), "b": verdict(False, 1.0)}) == "a"
    assert better_choice({"a": verdict(False, 2.0), "b": verdict(False, 1.0)}) == NEITHER
    assert better_choice({"a": verdict(False, 2.0, True), "b": verdict(False, 1.0, True)}) == BEYOND


def test_point_verdicts_are_the_suites_rule_over_the_seeds():
    """A band at each seed, H1 over it, the seeds combined: a seed that limit-cycles takes
    'qualifies' (not 'tracking'), a seed that erred takes every rule, a pressure not compared
    takes only 'tracking and pressure'."""
    from types import SimpleNamespace

    from hilqual.envelope.point import PointResult
    from hilqual.envelope.run import point_verdict
    from hilqual.metrics.health import HealthProblem

    spec = SimpleNamespace(nrmse_limit_pct=5.0, load_pressure_limit=1e7)
    point = SimpleNamespace(load_pressure_pa=1e6)

    def seed(k, tracking=2.0, pressure=3.0, healthy=True, error=None):
        cycle = HealthProblem("limit_cycle", "pressure_a_pa", "grows", 1.0, 2.0)
        return PointResult("rig", 0, k, "speed_tracking_nrmse_a_pct", tracking, pressure,
                           healthy, [] if healthy else [("limit_cycle", "pressure_a_pa")],
                           None if healthy else cycle, error)

    def rules(*results):
        v = point_verdict(list(results), spec, point)
        return v["qualifies"], v["tracking"], v["tracking_and_pressure"], v["health"]

    assert rules(seed(0), seed(1), seed(2)) == (True, True, True, "pass")
    assert rules(seed(0), seed(1, healthy=False), seed(2)) == (False, True, True, "fail")
    assert rules(seed(0), seed(1, tracking=5.1), seed(2)) == (False, False, False, "pass")
    assert rules(seed(0), seed(1, pressure=math.nan), seed(2)) == (True, True, False, "pass")
    assert rules(seed(0), seed(1, error="SimulationError: diverged"), seed(2)) == (
        False, False, False, "fail")
    assert rules() == (False, False, False, "fail")
