"""A trace read only when drawn: its shape is remembered by the file's bytes, the plot made
from it is the plot made from its frame (same height, same pixels), its fingerprint moves
with the file's bytes, and an unreadable trace is said as before."""

import hashlib

import numpy as np
import pandas as pd
import pytest

from hilqual.errors import TraceError
from hilqual.report import lazytrace, plots
from hilqual.report.figures import build_figure, figure_pixels
from hilqual.report.lazytrace import Trace, TraceShape
from hilqual.report.plotcache import PlotCache, drawing_version, fingerprint
from hilqual.report.run import read_trace_columns

VERSION = drawing_version("test")
WANTED = plots.TRACE_COLUMNS_USED


def _trace(path, step=500.0):
    t = np.arange(0.0, 2.0, 1e-3)
    ref = np.where(t >= 1.0, step, 300.0) * 6894.757
    pd.DataFrame({"time_s": t, "ref_pressure_a_pa": ref, "pressure_a_pa": 0.98 * ref,
                  "pressure_b_pa": np.full(t.size, np.nan), "valve_cmd_v": np.full(t.size, 6.0),
                  "torque_cmd_a_nm": np.sin(t)}).to_csv(path, index=False)
    return path


def _no_reading(monkeypatch):
    """No trace file is read from now on (a missing one is still said by the reader)."""
    def refuse(path, wanted):
        if path.is_file():
            raise AssertionError(f"{path} was read")
        return read_trace_columns(path, wanted)

    monkeypatch.setattr(lazytrace, "read_trace_columns", refuse)


def test_a_remembered_trace_is_read_only_when_its_plot_is_drawn(tmp_path, monkeypatch):
    path, cache = _trace(tmp_path / "P3.csv"), PlotCache(tmp_path / "cache")
    frame = read_trace_columns(path, WANTED)
    first = Trace(path, WANTED, cache=cache)          # not remembered yet: read at once
    assert first.shape == TraceShape.of(frame)
    with monkeypatch.context() as patch:
        _no_reading(patch)
        again = Trace(path, WANTED, cache=cache)
        plot = plots.time_trace(again, "P3-demo", quiet=Trace(path, WANTED, cache=cache))
        assert again.shape == first.shape
        assert fingerprint(plot, VERSION) == fingerprint(
            plots.time_trace(first, "P3-demo", quiet=Trace(path, WANTED, cache=cache)), VERSION)
    direct = plots.time_trace(frame, "P3-demo", quiet=frame)
    assert plot.height_in == direct.height_in and plot.caption == direct.caption
    assert figure_pixels(build_figure(plot)) == figure_pixels(build_figure(direct))


def test_the_fingerprint_follows_the_file_bytes_not_its_name(tmp_path):
    cache = PlotCache(tmp_path / "cache")
    one = Trace(_trace(tmp_path / "one.csv"), WANTED, cache=cache)
    same = Trace(_trace(tmp_path / "same.csv"), WANTED, cache=cache)
    other = Trace(_trace(tmp_path / "other.csv", step=501.0), WANTED, cache=cache)
    fewer = Trace(tmp_path / "one.csv", ["pressure_a_pa"], cache=cache)
    prints = [fingerprint(plots.time_trace(t, "P3-demo"), VERSION)
              for t in (one, same, other, fewer)]
    assert prints[0] == prints[1] and len(set(prints)) == 3


def test_the_shape_is_what_the_panels_asked_of_the_frame():
    t = np.arange(5.0)
    frame = pd.DataFrame({"time_s": t, "nan": np.full(5, np.nan), "flat": np.ones(5),
                          "inf": [1.0, np.inf, 1.0, np.nan, 1.0], "moves": t})
    shape = TraceShape.of(frame)
    assert shape.columns == ("time_s", "nan", "flat", "inf", "moves") and shape.rows == 5
    assert shape.with_data == {"time_s", "flat", "inf", "moves"}
    assert shape.varying == {"time_s", "inf", "moves"}     # nanmax > nanmin, inf counted
    assert TraceShape.from_json(shape.to_json()) == shape
    assert TraceShape.from_json(b"{torn") is None


def test_an_unreadable_trace_is_said_as_the_reader_says_it(tmp_path):
    cache = PlotCache(tmp_path / "cache")
    with pytest.raises(TraceError, match="trace file missing"):
        Trace(tmp_path / "gone.parquet", WANTED, cache=cache)
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    with pytest.raises(TraceError, match="time_s"):
        Trace(tmp_path / "bad.csv", WANTED, cache=cache)


def test_a_second_reading_of_a_run_reads_no_trace_and_keeps_every_plot(tmp_path, monkeypatch):
    """The report's reading of a run folder (build_content) the second time: no trace file
    is read, and every plot keeps its key, height and fingerprint."""
    from demo_run import write_demo_run

    from hilqual.report.content import build_content

    run = write_demo_run(tmp_path / "run")

    def described(content):
        return [(p.key, p.height_in, fingerprint(p, VERSION)) for p in content.all_plots()]

    first = described(build_content(run))
    with monkeypatch.context() as patch:
        _no_reading(patch)
        assert described(build_content(run)) == first
    assert any(key.endswith("-trace") for key, _, _ in first)


def test_the_traces_a_drawing_holds_are_read_before_drawers_are_forked(tmp_path):
    """read_traces reads each Trace a plot's drawing holds (in lists and nested functions
    too), once; a plot whose trace has become unreadable is left to its drawing."""
    from hilqual.report.lazytrace import read_traces
    from hilqual.report.plots import Plot

    cache = PlotCache(tmp_path / "cache")
    paths = [_trace(tmp_path / "one.csv"), _trace(tmp_path / "two.csv", step=400.0),
             _trace(tmp_path / "gone.csv", step=200.0)]
    for path in paths:   # their shapes remembered: the Traces below read nothing yet
        Trace(path, WANTED, cache=cache)
    one, two, gone = (Trace(path, WANTED, cache=cache) for path in paths)
    paths[2].unlink()
    held = [("a", one), ("b", two)]

    def inner():
        return held

    plots = [Plot("sweep", "t", "c", lambda fig: inner(), 2.0),
             plots_module_time_trace(one), Plot("gone", "t", "c", lambda fig: gone, 2.0)]
    assert one._frame is None and two._frame is None and gone._frame is None
    read_traces(plots)
    assert one._frame is not None and two._frame is not None and gone._frame is None


def plots_module_time_trace(trace):
    return plots.time_trace(trace, "P3-demo")


def test_a_trace_rewritten_after_its_digest_is_not_drawn_from(tmp_path):
    """The columns are read only if the file still has the bytes of its digest: a plot is
    never drawn (and kept in the plot cache) from other data than its fingerprint names."""
    cache = PlotCache(tmp_path / "cache")
    path = _trace(tmp_path / "P3.csv")
    Trace(path, WANTED, cache=cache)
    trace = Trace(path, WANTED, cache=cache)          # remembered: nothing read yet
    _trace(path, step=450.0)
    with pytest.raises(TraceError, match="changed while the report was being made"):
        trace.frame  # noqa: B018


def _parquet(path, identity, step=500.0):
    from hilqual.tracefile import write_trace_file

    path.parent.mkdir(parents=True, exist_ok=True)
    csv = _trace(path.with_suffix(".csv"), step=step)
    return write_trace_file(pd.read_csv(csv), path, identity=identity)


def test_a_parquet_trace_is_known_by_its_data_not_by_the_run_that_wrote_it(tmp_path):
    """The same data written by two runs (another run id and rig path in the file's
    identity, so other bytes) is one trace, whose plot the next run reads back from the
    plot cache; other values or other columns are another trace."""
    cache = PlotCache(tmp_path / "cache")
    first = _parquet(tmp_path / "a" / "S3.parquet", {"run_id": "20261225T000000Z-aaaaaa",
                                                    "rig": "/one/gatech-2005.toml"})
    second = _parquet(tmp_path / "b" / "S3.parquet", {"run_id": "20261225T010000Z-bbbbbb",
                                                     "rig": "/two/gatech-2005.toml"})
    other = _parquet(tmp_path / "c" / "S3.parquet", {"run_id": "20261225T000000Z-aaaaaa",
                                                    "rig": "/one/gatech-2005.toml"}, step=501.0)
    assert first.read_bytes() != second.read_bytes()
    digests = [Trace(p, WANTED, cache=cache).digest for p in (first, second, other)]
    assert digests[0] == digests[1] != digests[2]
    frame = pd.read_csv(first.with_suffix(".csv")).rename(columns={"valve_cmd_v": "spool_pos"})
    from hilqual.tracefile import write_trace_file

    (tmp_path / "d").mkdir()
    renamed = write_trace_file(frame, tmp_path / "d" / "S3.parquet",
                               identity={"run_id": "20261225T000000Z-aaaaaa"})
    assert Trace(renamed, WANTED, cache=cache).digest != digests[0]


def test_a_file_that_is_not_parquet_inside_is_known_by_its_bytes(tmp_path):
    path = tmp_path / "odd.parquet"
    for data in (b"", b"PAR1", b"PAR1\x00\x00\x00\x00PAR1", b"PAR1 no footer PAR1" * 3):
        path.write_bytes(data)
        assert lazytrace.content_digest(path, data) == hashlib.sha256(data).hexdigest()
