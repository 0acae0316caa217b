"""The trace cache: a CSV trace parsed once is read back as the very frame pandas parsed; a
trace written again, another set of columns or a torn cache file is parsed again."""

import os

import numpy as np
import pandas as pd

from hilqual.report.run import read_trace_columns
from hilqual.report.tracecache import TraceCache, cached_columns

WANTED = ["pressure_a_pa", "env_*"]


def _trace(path, scale=1.0):
    t = np.arange(0, 2.0, 1e-3)
    pd.DataFrame({"time_s": t, "pressure_a_pa": scale * 1e6 * np.sin(t),
                  "env_load_n": np.cos(t), "env_mode": (t > 1).astype(np.int64),
                  "speed_meas_a_rad_s": t}).to_csv(path, index=False)
    return path


def _counting(path, wanted, calls):
    def parse():
        calls.append(path)
        return pd.read_csv(path, usecols=["time_s", *[w for w in wanted if "*" not in w],
                                          "env_load_n", "env_mode"])
    return parse


def test_a_second_read_is_the_parsed_frame(tmp_path):
    path, cache, calls = _trace(tmp_path / "a.csv"), TraceCache(tmp_path / "cache"), []
    first = cached_columns(path, WANTED, _counting(path, WANTED, calls), cache)
    second = cached_columns(path, WANTED, _counting(path, WANTED, calls), cache)
    assert len(calls) == 1
    pd.testing.assert_frame_equal(first, second, check_exact=True)
    assert list(first.dtypes) == list(second.dtypes)
    assert first.columns.dtype == second.columns.dtype
    assert isinstance(second.index, pd.RangeIndex)


def test_rewritten_trace_other_columns_and_torn_file_are_parsed_again(tmp_path):
    path, cache, calls = _trace(tmp_path / "a.csv"), TraceCache(tmp_path / "cache"), []
    cached_columns(path, WANTED, _counting(path, WANTED, calls), cache)
    _trace(path, scale=2.0)
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1000))
    again = cached_columns(path, WANTED, _counting(path, WANTED, calls), cache)
    assert len(calls) == 2 and again["pressure_a_pa"].max() > 1.5e6
    cached_columns(path, ["pressure_a_pa"], _counting(path, ["pressure_a_pa"], calls), cache)
    assert len(calls) == 3
    for kept in (tmp_path / "cache").glob("*.npz"):
        kept.write_bytes(kept.read_bytes()[:-7])
    cached_columns(path, WANTED, _counting(path, WANTED, calls), cache)
    assert len(calls) == 4


def test_read_trace_columns_gives_the_same_frame_from_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HILQUAL_CACHE_DIR", str(tmp_path / "cache"))
    path = _trace(tmp_path / "b.csv")
    parsed = read_trace_columns(path, WANTED)
    assert list((tmp_path / "cache" / "report-traces").glob("*.npz"))
    read_back = read_trace_columns(path, WANTED)
    pd.testing.assert_frame_equal(parsed, read_back, check_exact=True)
    assert list(parsed.columns) == ["time_s", "pressure_a_pa", "env_load_n", "env_mode"]


def test_a_text_column_is_not_kept(tmp_path):
    path, cache, calls = tmp_path / "c.csv", TraceCache(tmp_path / "cache"), []
    pd.DataFrame({"time_s": [0.0, 1.0], "note": ["a", "b"]}).to_csv(path, index=False)

    def parse():
        calls.append(1)
        return pd.read_csv(path)

    cached_columns(path, ["note"], parse, cache)
    cached_columns(path, ["note"], parse, cache)
    assert len(calls) == 2
