"""hilqual.tracefile: Parquet traces read back exactly, with their units and run identity;
CSV as before; every read problem names the file."""

import io
import tempfile

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hilqual.errors import TraceError
from hilqual.tracefile import (read_trace_file, trace_file_columns, trace_file_metadata,
                               trace_suffix, write_trace_file)
from hilqual.traceio import read_trace


def _trace(n: int = 500, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    return pd.DataFrame({"time_s": t, "pressure_a_pa": 3.4e6 + 5e4 * rng.standard_normal(n),
                         "speed_meas_b_rad_s": np.sin(40 * t) * 31.4,
                         "ref_speed_a_rad_s": np.full(n, np.nan), "moog_cmd": rng.random(n)})


def _bits(values) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).view(np.uint64)


def test_parquet_reads_back_bit_for_bit_with_nan_and_signed_zero(tmp_path):
    trace = _trace()
    trace.loc[3, "pressure_a_pa"] = -0.0
    trace.loc[4, "pressure_a_pa"] = 5e-324
    path = write_trace_file(trace, tmp_path / "x.parquet")
    back = read_trace_file(path)
    assert list(back.columns) == list(trace.columns)
    for column in trace.columns:
        assert back[column].dtype == np.float64
        assert np.array_equal(_bits(back[column]), _bits(trace[column])), column


@settings(max_examples=25, deadline=None)
@given(arrays(np.float64, st.integers(2, 300),
              elements=st.floats(allow_nan=True, allow_infinity=True, width=64)))
def test_any_float64_column_survives_exactly(values):
    frame = pd.DataFrame({"time_s": np.arange(values.size) * 1e-3, "flow_a_m3_s": values})
    with tempfile.TemporaryDirectory() as folder:
        back = read_trace_file(write_trace_file(frame, f"{folder}/y.parquet"))
    assert np.array_equal(_bits(back["flow_a_m3_s"]), _bits(values))


def test_float32_columns_hold_their_resolution_and_read_as_float64(tmp_path):
    trace = _trace()
    path = write_trace_file(trace, tmp_path / "x.parquet", float32=["pressure_a_pa"])
    back = read_trace_file(path)
    assert back["pressure_a_pa"].dtype == np.float64
    expected = trace["pressure_a_pa"].to_numpy().astype(np.float32).astype(np.float64)
    assert np.array_equal(back["pressure_a_pa"].to_numpy(), expected)
    # float32 keeps 24 bits: within half a unit in the last place of each value
    error = np.abs(back["pressure_a_pa"].to_numpy() - trace["pressure_a_pa"].to_numpy())
    assert np.all(error <= np.spacing(np.abs(expected).astype(np.float32)).astype(float) / 2)
    assert np.array_equal(_bits(back["time_s"]), _bits(trace["time_s"]))


def test_metadata_names_each_unit_and_the_run(tmp_path):
    identity = {"run_id": "20261224T000000Z-abc", "experiment": "P3-pressure-step-final",
                "seed": 7, "point_values": {"environment.inertia": "250 kg*m^2"}}
    path = write_trace_file(_trace(), tmp_path / "x.parquet", identity=identity)
    meta = trace_file_metadata(path)
    assert meta["schema"] == 1
    assert meta["identity"] == identity
    assert meta["units"] == {"time_s": "s", "pressure_a_pa": "Pa", "speed_meas_b_rad_s": "rad/s",
                             "ref_speed_a_rad_s": "rad/s", "moog_cmd": "dimensionless"}
    assert trace_file_columns(path) == list(_trace().columns)


def test_only_the_columns_asked_for_are_read(tmp_path):
    path = write_trace_file(_trace(), tmp_path / "x.parquet")
    back = read_trace_file(path, ["speed_meas_b_rad_s", "not_there_pa"])
    assert list(back.columns) == ["time_s", "speed_meas_b_rad_s"]


def test_csv_is_the_savetxt_form_and_has_no_metadata(tmp_path):
    trace = _trace(50)
    path = write_trace_file(trace, tmp_path / "x.csv", identity={"run_id": "r"})
    handle = io.BytesIO()
    np.savetxt(handle, trace.to_numpy(), fmt="%.7g", delimiter=",",
               header=",".join(trace.columns), comments="")
    assert path.read_bytes() == handle.getvalue()
    assert trace_file_metadata(path) == {}
    assert np.allclose(read_trace_file(path)["pressure_a_pa"], trace["pressure_a_pa"], rtol=1e-6)


def test_the_same_trace_gives_the_same_bytes(tmp_path):
    a = write_trace_file(_trace(), tmp_path / "a.parquet", identity={"seed": 1})
    b = write_trace_file(_trace(), tmp_path / "b.parquet", identity={"seed": 1})
    assert a.read_bytes() == b.read_bytes()


def test_read_trace_takes_parquet_like_csv(tmp_path):
    trace = _trace()
    frame = read_trace(write_trace_file(trace, tmp_path / "x.parquet"),
                       columns=["pressure_a_pa"])
    assert np.array_equal(frame["pressure_a_pa"].to_numpy(), trace["pressure_a_pa"].to_numpy())


@pytest.mark.parametrize("name, content, problem", [
    ("bad.parquet", b"PAR1 not really", "cannot be read as a trace"),
    ("empty.parquet", b"", "cannot be read as a trace"),
    ("missing.parquet", None, "no such file"),
])
def test_a_bad_file_is_a_trace_error_naming_it(tmp_path, name, content, problem):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(TraceError) as info:
        read_trace_file(path)
    assert problem in str(info.value) and name in str(info.value)


def test_other_suffixes_are_refused(tmp_path):
    with pytest.raises(ValueError, match=r"\.parquet or \.csv"):
        write_trace_file(_trace(), tmp_path / "x.txt")
    with pytest.raises(TraceError, match="unsupported trace type"):
        read_trace_file(tmp_path / "x.txt")
    with pytest.raises(ValueError, match="parquet or csv"):
        trace_suffix("hdf5")
    assert trace_suffix("parquet") == ".parquet" and trace_suffix("csv") == ".csv"
