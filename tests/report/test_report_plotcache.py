"""The plot cache: a plot drawn before with the same data is read back, byte for byte; any
change of what it draws is a new fingerprint; what cannot be fingerprinted is always drawn."""

import numpy as np
import pandas as pd

from hilqual.report.figures import FigureJobs, build_figure, figure_pixels, figure_svg
from hilqual.report.plotcache import PlotCache, drawing_version, fingerprint
from hilqual.report.plots import Plot, StepMarks

VERSION = drawing_version("test")


def _line_plot(key: str, frame: pd.DataFrame, marks: StepMarks | None = None,
               height: float = 2.0) -> Plot:
    def draw(fig):
        ax = fig.subplots()
        ax.plot(frame["time_s"].to_numpy(), frame["y"].to_numpy(), label=str(marks))
        ax.set_title(key)

    return Plot(key, "a line", "a caption", draw, height)


def _frame(scale: float = 1.0) -> pd.DataFrame:
    t = np.linspace(0.0, 1.0, 200)
    return pd.DataFrame({"time_s": t, "y": scale * np.sin(7 * t)})


def test_a_second_render_reads_every_plot_back_byte_for_byte(tmp_path):
    plots = [_line_plot("one", _frame()), _line_plot("two", _frame(2.0))]
    cache = PlotCache(tmp_path)
    with FigureJobs(plots, parallel=False, cache=cache) as first:
        assert first.to_draw == 2
        drawn = ({p.key: first.pixels(p.key) for p in plots}, first.svgs())
    with FigureJobs(plots, parallel=False, cache=cache) as second:
        assert second.to_draw == 0
        read = ({p.key: second.pixels(p.key) for p in plots}, second.svgs())
    assert read == drawn
    fresh = build_figure(plots[0])
    assert drawn[0]["one"] == figure_pixels(fresh) and drawn[1]["one"] == figure_svg(fresh)


def test_the_forked_worker_fills_the_cache_too(tmp_path):
    plots = [_line_plot("one", _frame())]
    with FigureJobs(plots, cache=PlotCache(tmp_path)) as jobs:
        drawn = jobs.pixels("one"), jobs.svgs()
    with FigureJobs(plots, cache=PlotCache(tmp_path)) as again:
        assert again.to_draw == 0 and (again.pixels("one"), again.svgs()) == drawn


def test_what_a_plot_draws_is_in_its_fingerprint():
    base = fingerprint(_line_plot("one", _frame(), StepMarks(band=0.02)), VERSION)
    assert base == fingerprint(_line_plot("one", _frame(), StepMarks(band=0.02)), VERSION)
    changed = _frame()
    changed.loc[100, "y"] += 1e-12
    others = [_line_plot("one", changed, StepMarks(band=0.02)),
              _line_plot("one", _frame(), StepMarks(band=0.05)),
              _line_plot("one", _frame(), StepMarks(band=0.02), height=2.5),
              _line_plot("uno", _frame(), StepMarks(band=0.02))]
    prints = {fingerprint(p, VERSION) for p in others}
    assert None not in prints and base not in prints and len(prints) == len(others)
    assert fingerprint(_line_plot("one", _frame(), StepMarks(band=0.02)),
                       drawing_version("other settings")) != base


def test_a_closure_holding_an_unknown_object_is_always_drawn(tmp_path):
    unknown = object()

    def draw(fig):
        fig.subplots().set_title(str(id(unknown)))

    plot = Plot("odd", "odd", "", draw, 1.0)
    assert fingerprint(plot, VERSION) is None
    for _ in range(2):
        with FigureJobs([plot], parallel=False, cache=PlotCache(tmp_path)) as jobs:
            assert jobs.to_draw == 1
    assert list(tmp_path.iterdir()) == []


def test_a_torn_cache_file_is_drawn_again(tmp_path):
    plots = [_line_plot("one", _frame())]
    with FigureJobs(plots, parallel=False, cache=PlotCache(tmp_path)) as jobs:
        drawn = jobs.pixels("one")
    (torn,) = tmp_path.glob("*.pix")
    torn.write_bytes(torn.read_bytes()[:-10])
    with FigureJobs(plots, parallel=False, cache=PlotCache(tmp_path)) as again:
        assert again.to_draw == 1 and again.pixels("one") == drawn


def test_prune_keeps_the_most_recently_used(tmp_path):
    cache = PlotCache(tmp_path)
    for n in range(8):
        cache.put(f"k{n}", "svg", bytes(1000))
        (tmp_path / f"k{n}.svg").touch()
        __import__("os").utime(tmp_path / f"k{n}.svg", (n, n))
    cache.prune(max_bytes=6000)
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"k{n}.svg" for n in range(4, 8)]


def test_prune_skips_a_file_another_process_removed_meanwhile(tmp_path, monkeypatch):
    """A file another process renamed or removed between the listing and its stat (a
    temporary file put in place, another prune) is skipped and the rest is still pruned (the
    listing closed: no ResourceWarning)."""
    import os

    cache = PlotCache(tmp_path)
    for n in range(6):
        cache.put(f"k{n}", "pix", bytes(2000))
    real = os.scandir

    class Racing:
        """The folder's listing, taken just before another process removed one file."""

        def __init__(self, path):
            with real(path) as entries:
                self.entries = list(entries)
            os.unlink(self.entries[0].path)

        def __iter__(self):
            return iter(self.entries)

        def __enter__(self):
            return iter(self.entries)

        def __exit__(self, *exc):
            return False

        def close(self):
            pass

    monkeypatch.setattr(os, "scandir", Racing)
    cache.prune(max_bytes=6000)
    monkeypatch.undo()
    assert sum(p.stat().st_size for p in tmp_path.iterdir()) <= 0.75 * 6000
