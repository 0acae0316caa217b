"""Trace baselines on synthetic traces: a trace against its reference file, the approved
traces a run leaves, and the [trace_baseline] of an experiment file."""

import json

import numpy as np
import pandas as pd
import pytest

from hilqual.baselines.approved import approved_trace_path, write_approved_traces
from hilqual.baselines.compare import compare_trace
from hilqual.baselines.document import add_trace_baselines
from hilqual.baselines.tolerances import (DEFAULT_FLOORS, BaselineSpec, default_spec,
                                          fits_float32)
from hilqual.tracefile import read_trace_file, trace_file_metadata, write_trace_file
from hilqual.units import psi_to_pa

T = np.round(np.arange(0, 3.0, 1e-3), 9)
IDENTITY = {"experiment": "S3-x", "experiment_sha256": "abc", "seed": 0, "point_values": {},
            "run_id": "approved-run"}


def _trace(shift_s: float = 0.0, bump_pa: float = 0.0) -> pd.DataFrame:
    step = (T >= 1.0 + shift_s - 1e-9).astype(float)
    pressure = psi_to_pa(500.0) + psi_to_pa(300.0) * step
    pressure[2000] += bump_pa
    return pd.DataFrame({"time_s": T, "pressure_a_pa": pressure,
                         "speed_meas_a_rad_s": 31.4 * step,
                         "pressure_b_pa": np.full(T.size, psi_to_pa(100.0))})


def _write(tmp_path, name, frame, **identity):
    return write_trace_file(frame, tmp_path / f"{name}.parquet", identity={**IDENTITY, **identity})


SPEC = BaselineSpec(("pressure_a_pa", "speed_meas_a_rad_s", "pressure_b_pa"), True, 0.010, 0.01)


def test_the_same_trace_is_identical_and_inside(tmp_path):
    ref = _write(tmp_path, "ref", _trace())
    run = _write(tmp_path, "run", _trace(), run_id="later")
    entries = compare_trace(run, ref, SPEC, name="S3-x")
    assert [e["status"] for e in entries] == ["pass"] * 3
    assert all(e["identical"] and e["reason"] == "identical to the reference" for e in entries)
    assert entries[0]["reference_run_id"] == "approved-run"


def test_a_late_step_leaves_at_the_tolerance_and_a_bump_at_its_time(tmp_path):
    ref = _write(tmp_path, "ref", _trace())
    late = compare_trace(_write(tmp_path, "late", _trace(shift_s=0.025)), ref, SPEC)
    pressure = late[0]
    assert pressure["status"] == "fail" and pressure["first_exit_side"] == "below"
    assert pressure["first_exit_s"] == pytest.approx(1.010)
    assert "leaves its tube at t = 1.010 s" in pressure["reason"] and "psi" in pressure["reason"]
    assert late[2]["status"] == "pass" and late[2]["identical"]      # pressure_b_pa unmoved
    bumped = compare_trace(_write(tmp_path, "bump", _trace(bump_pa=psi_to_pa(30.0))), ref, SPEC)
    assert bumped[0]["status"] == "fail" and bumped[0]["first_exit_s"] == pytest.approx(2.0)
    small = compare_trace(_write(tmp_path, "small", _trace(bump_pa=psi_to_pa(2.0))), ref, SPEC)
    assert small[0]["status"] == "pass" and not small[0]["identical"]
    assert "inside the tube" in small[0]["reason"]


@pytest.mark.parametrize("identity, why", [
    ({"seed": 5}, "another noise seed"),
    ({"experiment_sha256": "def"}, "another version of the experiment file"),
    ({"point_values": {"environment.inertia": "100 kg*m^2"}}, "another sweep point"),
])
def test_unlike_traces_are_not_compared(tmp_path, identity, why):
    ref = _write(tmp_path, "ref", _trace())
    run = _write(tmp_path, "run", _trace(shift_s=0.1), **identity)
    entries = compare_trace(run, ref, SPEC)
    assert {e["status"] for e in entries} == {"not compared"}
    assert why in entries[0]["reason"]
    # hilqual compare compares any two
    assert compare_trace(run, ref, SPEC, like=False)[0]["status"] == "fail"


def test_missing_references_and_columns_say_why(tmp_path):
    run = _write(tmp_path, "run", _trace())
    nothing = compare_trace(run, tmp_path / "none.parquet", SPEC)
    assert {e["status"] for e in nothing} == {"not compared"}
    assert "approve a run" in nothing[0]["reason"]
    ref = _write(tmp_path, "ref", _trace().drop(columns=["pressure_b_pa"]))
    named = compare_trace(run, ref, SPEC)
    assert named[2]["status"] == "not compared" and "reference trace has no such column" \
        in named[2]["reason"]
    # a default signal the rig does not write (no speed_meas_b) is left out silently
    defaults = compare_trace(run, _write(tmp_path, "ref2", _trace()), default_spec())
    assert [e["signal"] for e in defaults] == ["pressure_a_pa", "pressure_b_pa",
                                               "speed_meas_a_rad_s"]


def test_the_value_tolerance_is_a_share_of_the_range_with_a_floor():
    spec = default_spec()
    assert spec.value_tolerance("pressure_a_pa", np.array([0.0, psi_to_pa(1000.0)])) \
        == pytest.approx(psi_to_pa(10.0))
    assert spec.value_tolerance("pressure_a_pa", np.zeros(3)) == DEFAULT_FLOORS["Pa"]
    assert spec.value_tolerance("flow_a_m3_s", np.zeros(3)) == 0.0
    assert BaselineSpec.from_dict(spec.to_dict()) == BaselineSpec(
        spec.signals, False, spec.time_tolerance_s, spec.relative_tolerance,
        {s: spec.floor(s) for s in spec.signals})


def test_float32_only_where_it_rounds_far_below_the_tolerance():
    pressure = psi_to_pa(np.linspace(0, 3000, 100))
    assert fits_float32(pressure, psi_to_pa(5.0))
    assert not fits_float32(pressure, 1e-3)         # a tube of 1 mPa would see float32's 1 Pa
    assert not fits_float32(np.array([1e300]), 1.0)  # beyond float32's range


def _run_document(tmp_path, frame, name="S3-x"):
    folder = tmp_path / "run"
    write_trace_file(frame, folder / "traces" / f"{name}.parquet", identity=IDENTITY)
    return folder, {"rig": {"name": "gatech-2005"}, "citations": [],
                    "gate": {"verdict": "pass", "exit_code": 0}, "summary": {},
                    "experiments": [{"id": name, "trace": f"traces/{name}.parquet"}]}


def test_approved_traces_are_compact_and_read_back(tmp_path):
    folder, document = _run_document(tmp_path, _trace().assign(valve_cmd_v=6.0))
    add_trace_baselines(document, folder, {"S3-x": SPEC}, None)
    approved = tmp_path / "approved" / "gatech-2005"
    (approved).mkdir(parents=True)
    (approved / "gone.parquet").write_bytes(b"stale")
    written = write_approved_traces(document, folder, approved)
    assert sorted(p.name for p in approved.iterdir()) == ["S3-x.parquet"]
    assert written["S3-x"]["signals"] == list(SPEC.signals)
    assert written["S3-x"]["float32"] == list(SPEC.signals)
    back = read_trace_file(approved_trace_path(approved, "S3-x"))
    assert list(back.columns) == ["time_s", *SPEC.signals]          # the compared columns only
    original = _trace()
    for column in SPEC.signals:
        assert np.allclose(back[column], original[column], rtol=1e-7, atol=0)
    assert np.array_equal(back["time_s"].to_numpy(), T)             # time kept float64
    assert trace_file_metadata(approved_trace_path(approved, "S3-x"))["identity"] == IDENTITY
    # a results.json from before trace baselines leaves the approved traces alone
    _, old = _run_document(tmp_path / "old", _trace())
    assert write_approved_traces(old, tmp_path / "old" / "run", approved) == {}
    assert (approved / "S3-x.parquet").is_file()


def test_a_run_against_its_approved_traces_records_the_gate(tmp_path):
    folder, document = _run_document(tmp_path, _trace())
    add_trace_baselines(document, folder, {"S3-x": SPEC}, None)
    approved = tmp_path / "approved"
    write_approved_traces(document, folder, approved)
    later, moved = _run_document(tmp_path / "later", _trace(shift_s=0.05))
    regressions = add_trace_baselines(moved, later, {"S3-x": SPEC}, approved)
    assert [r["signal"] for r in regressions] == ["pressure_a_pa", "speed_meas_a_rad_s"]
    assert regressions[0]["experiment"] == "S3-x"
    assert moved["gate"]["trace_baseline"] == {"folder": str(approved), "compared": 3,
                                               "left_tube": 2, "not_compared": 0}
    assert moved["experiments"][0]["trace_baseline"]["time_tolerance_s"] == 0.010
    assert any(c["key"] == "ModelicaCsvCompare" for c in moved["citations"])
    json.dumps(moved, allow_nan=False)    # plain JSON values only


@pytest.mark.parametrize("overrides, key, problem", [
    ({"trace_baseline.signals": ["pressure_x_pa"]}, "trace_baseline.signals[0]",
     "did you mean"),
    ({"trace_baseline.time_tolerance": "5 psi"}, "trace_baseline.time_tolerance", "[time]"),
    ({"trace_baseline.value_tolerance": {"pressure_a_pa": "3 s"}},
     "trace_baseline.value_tolerance", "pressure_a_pa"),
    ({"trace_baseline.signals": ["pressure_a_pa"],
      "trace_baseline.value_tolerance": {"pressure_b_pa": "5 psi"}}, "trace_baseline",
     "does not compare"),
    ({"trace_baseline.relative_tolerance": 2.0}, "trace_baseline.relative_tolerance", "1"),
])
def test_a_bad_trace_baseline_names_the_file_and_key(overrides, key, problem):
    from hilqual.catalogue.loader import load_experiment
    from hilqual.errors import CatalogueError
    from hilqual.paths import DEFAULT_CATALOGUE
    from hilqual.qualify.figures import load_figures

    with pytest.raises(CatalogueError) as info:
        load_experiment(DEFAULT_CATALOGUE / "S3-speed-step.toml", figures=load_figures(),
                        overrides=overrides)
    text = str(info.value)
    assert "S3-speed-step.toml" in text and key in text and problem in text, text


def test_a_trace_baseline_in_the_file_resolves_against_the_defaults():
    from hilqual.baselines.tolerances import baseline_spec
    from hilqual.catalogue.loader import load_experiment
    from hilqual.paths import DEFAULT_CATALOGUE
    from hilqual.qualify.figures import load_figures

    experiment = load_experiment(DEFAULT_CATALOGUE / "S3-speed-step.toml", figures=load_figures(),
                                 overrides={"trace_baseline.signals": ["pressure_b_pa"],
                                            "trace_baseline.time_tolerance": "4 ms",
                                            "trace_baseline.value_tolerance":
                                                {"pressure_b_pa": "15 psi"}})
    spec = baseline_spec(experiment)
    assert spec.signals == ("pressure_b_pa",) and spec.named
    assert spec.time_tolerance_s == pytest.approx(0.004)
    assert spec.floor("pressure_b_pa") == pytest.approx(psi_to_pa(15.0))
    assert spec.relative_tolerance == default_spec().relative_tolerance
