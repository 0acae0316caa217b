"""Reference traces with provenance (qualify/reference.py) and the comparison of a run's
traces with them (qualify/comparison.py), whose records the report shows."""

import shutil

import numpy as np
import pandas as pd
import pytest

from hilqual.errors import TraceError
from hilqual.qualify.comparison import REFERENCE_TRACES, compare_reference, reference_comparisons
from hilqual.qualify.reference import load_reference_trace

SYNTHETIC = REFERENCE_TRACES / "synthetic_fig57_raise_lower.csv"


def test_shipped_trace_is_synthetic_and_says_so():
    ref = load_reference_trace(SYNTHETIC)
    assert ref.kind == "synthetic" and "synthetic" in ref.name
    assert ref.source and ref.licence
    assert "measured" not in ref.description.lower().replace("not measured", "")
    assert list(ref.frame.columns)[0] == "time_s"


def _copy(tmp_path, name="synthetic_fig57_raise_lower"):
    folder = tmp_path / "traces"
    folder.mkdir(parents=True, exist_ok=True)
    csv = folder / f"{name}.csv"
    shutil.copy(SYNTHETIC, csv)
    shutil.copy(SYNTHETIC.with_name(SYNTHETIC.stem + ".provenance.toml"),
                folder / f"{name}.provenance.toml")
    return csv


def _edit(csv, change):
    frame = pd.read_csv(csv)
    change(frame)
    frame.to_csv(csv, index=False)


def _nan(frame):
    frame.loc[50, "pressure_cap_pa"] = np.nan


def _backwards(frame):
    frame.loc[100, "time_s"] = frame.loc[98, "time_s"]


def _drop(frame):
    del frame["pressure_rod_pa"]


@pytest.mark.parametrize("change, message", [
    (_nan, r"pressure_cap_pa.*NaN"),
    (_backwards, r"time_s.*increasing"),
    (_drop, r"no column 'pressure_rod_pa'"),
])
def test_bad_trace_refused_naming_the_file(tmp_path, change, message):
    csv = _copy(tmp_path)
    _edit(csv, change)
    with pytest.raises(TraceError, match=message) as info:
        load_reference_trace(csv)
    assert str(csv) in str(info.value)


def test_no_provenance_refused(tmp_path):
    csv = _copy(tmp_path)
    csv.with_name(csv.stem + ".provenance.toml").unlink()
    with pytest.raises(TraceError, match="no provenance sidecar") as info:
        load_reference_trace(csv)
    assert str(csv) in str(info.value)


@pytest.mark.parametrize("old, new, message", [
    ('kind = "synthetic"', 'kind = "measured"', "synthetic"),
    ('kind = "synthetic"', 'kind = "guessed"', "kind must be one of"),
    ('licence = "MIT (as hilqual)"', 'licence = ""', "licence"),
    ('pressure_cap_pa = "Pa"', 'pressure_cap_pa = "psi"', "suffix asks for 'Pa'"),
])
def test_bad_sidecar_refused(tmp_path, old, new, message):
    csv = _copy(tmp_path)
    sidecar = csv.with_name(csv.stem + ".provenance.toml")
    sidecar.write_text(sidecar.read_text().replace(old, new))
    with pytest.raises(TraceError, match=message):
        load_reference_trace(csv)


def test_measured_trace_may_not_be_named_synthetic(tmp_path):
    csv = _copy(tmp_path, "fig57_recording")
    with pytest.raises(TraceError, match="synthetic"):
        load_reference_trace(csv)   # kind = synthetic, but the name does not say so


def _shifted_trace(shift_s=0.3):
    ref = load_reference_trace(SYNTHETIC)
    t = ref.frame["time_s"].to_numpy()
    return pd.DataFrame({"time_s": t, "pressure_a_pa": np.interp(t - shift_s, t, ref.frame[
        "pressure_rod_pa"]), "pressure_b_pa": np.interp(t - shift_s, t,
                                                        ref.frame["pressure_cap_pa"])})


def test_comparison_aligns_and_scores():
    out = {c["reference_column"]: c for c in compare_reference(load_reference_trace(SYNTHETIC),
                                                               _shifted_trace())}
    # one sample of the reference's 10 ms time base
    np.testing.assert_allclose(out["pressure_rod_pa"]["shift_s"], 0.3, atol=0.011)
    assert out["pressure_rod_pa"]["nrmse"] < 0.05
    assert out["pressure_cap_pa"]["correlation"] > 0.95
    assert out["pressure_rod_pa"]["error"] == ""


def test_missing_emulation_column_is_a_record():
    trace = _shifted_trace().drop(columns=["pressure_b_pa"])
    out = {c["reference_column"]: c for c in compare_reference(load_reference_trace(SYNTHETIC),
                                                               trace)}
    assert "no column pressure_b_pa" in out["pressure_cap_pa"]["error"]
    assert np.isnan(out["pressure_cap_pa"]["nrmse"])


def test_reference_comparisons_records(tmp_path):
    good = _copy(tmp_path)
    folder = good.parent
    bad = _copy(tmp_path, "synthetic_with_nan")
    _edit(bad, _nan)
    shutil.copy(good, good.with_name("synthetic_orphan.csv"))            # no sidecar
    exps = [{"id": "B3-boom-raise-lower"}, {"id": "B6-boom-stop"}]
    frames = {"B3-boom-raise-lower": _shifted_trace()}
    records = {r["reference"]: r for r in reference_comparisons(exps, frames.get, folder)}
    assert set(records) == {"synthetic_fig57_raise_lower", "synthetic_with_nan",
                            "synthetic_orphan"}
    assert "NaN" in records["synthetic_with_nan"]["problem"]
    assert "no provenance sidecar" in records["synthetic_orphan"]["problem"]
    ok = records["synthetic_fig57_raise_lower"]
    assert ok["problem"] == "" and ok["kind"] == "synthetic" and ok["licence"]
    assert [c["experiment"] for c in ok["comparisons"]] == ["B3-boom-raise-lower"]
    assert len(ok["comparisons"][0]["columns"]) == 2
    none = reference_comparisons([{"id": "B3-x"}], lambda exp_id: None, folder)
    ok = next(r for r in none if r["reference"] == "synthetic_fig57_raise_lower")
    assert ok["comparisons"] == [{"experiment": "B3-x", "columns": [],
                                  "error": "the experiment has no trace"}]
