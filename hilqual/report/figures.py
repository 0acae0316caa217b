"""Each plot of a report drawn once: PNG for report.pdf, then SVG for report.html.

A plot's figure is built once (:attr:`Plot.draw`) and written twice: as an RGB PNG at
:data:`PNG_DPI` for the PDF (WeasyPrint lays out a raster image in a fraction of the time an
SVG of a few thousand elements takes) and as the slimmed SVG of :func:`hilqual.report.html.
plot_svg` for the page.  :class:`FigureJobs` does it in a forked worker process, every PNG
first (the PDF waits for them), then every SVG, so the parent lays out the PDF meanwhile;
without ``fork``, on one core or with ``parallel=False`` everything is drawn here, in the
same order.  The bytes are the same either way (matplotlib's Agg and SVG writers are
deterministic with the report's ``svg.hashsalt``).
"""

from __future__ import annotations

import io
import multiprocessing
import os
from concurrent.futures import Future, ProcessPoolExecutor

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from hilqual.report.plots import RC_PARAMS, Plot

__all__ = ["PNG_DPI", "build_figure", "figure_png", "figure_svg", "FigureJobs"]

#: resolution of the PDF's plots [1/in]: a plot 8.6 in wide printed 7.4 in wide on A4 is
#: about 175 dots per inch on paper, the 7 pt tick labels sharp at 100 % zoom
PNG_DPI = 150
#: zlib level of the PNGs (WeasyPrint embeds their compressed rows as they are)
PNG_COMPRESS_LEVEL = 6


def build_figure(plot: Plot) -> Figure:
    """A new figure [``PLOT_WIDTH_IN`` x ``plot.height_in`` in] with ``plot`` drawn on it."""
    from hilqual.report.html import PLOT_WIDTH_IN

    with matplotlib.rc_context(RC_PARAMS):
        fig = Figure(figsize=(PLOT_WIDTH_IN, plot.height_in))
        plot.draw(fig)
    return fig


def figure_png(fig: Figure, dpi: float = PNG_DPI) -> bytes:
    """``fig`` as an opaque RGB PNG at ``dpi`` [1/in] (no alpha channel: the figure's
    background is white, and a PDF image with alpha needs a second, soft-mask image)."""
    from PIL import Image

    with matplotlib.rc_context(RC_PARAMS):
        canvas = FigureCanvasAgg(fig)
        screen_dpi = fig.dpi
        fig.set_dpi(dpi)
        try:
            rgba, size = canvas.print_to_buffer()
        finally:
            fig.set_dpi(screen_dpi)
    buf = io.BytesIO()
    Image.frombuffer("RGBA", size, rgba, "raw", "RGBA", 0, 1).convert("RGB").save(
        buf, format="PNG", compress_level=PNG_COMPRESS_LEVEL)
    return buf.getvalue()


def figure_svg(fig: Figure) -> bytes:
    """``fig`` as the report's slimmed SVG (:func:`hilqual.report.html.slim_svg`)."""
    from hilqual.report.html import slim_svg

    with matplotlib.rc_context(RC_PARAMS):
        buf = io.BytesIO()
        fig.savefig(buf, format="svg", metadata={"Date": None})
    return slim_svg(buf.getvalue())


_PLOTS: list[Plot] = []        # the plots a forked worker draws (set before the fork)
_FIGURES: dict[int, Figure] = {}   # in the worker: figures built for a PNG, kept for the SVG


def _figure(index: int) -> Figure:
    if index not in _FIGURES:
        _FIGURES[index] = build_figure(_PLOTS[index])
    return _FIGURES[index]


def _png_task(index: int) -> bytes:
    return figure_png(_figure(index))


def _svg_task(index: int) -> bytes:
    svg = figure_svg(_figure(index))
    del _FIGURES[index]
    return svg


def _done(value) -> Future:
    future: Future = Future()
    future.set_result(value)
    return future


class FigureJobs:
    """The PNGs and SVGs of ``plots``, drawn in a forked worker (or here): a context manager.

    ``png(key)`` is the future PNG of a plot; ``svgs()`` waits for every SVG.  With
    ``png=False`` or ``svg=False`` that output is not drawn.
    """

    def __init__(self, plots: list[Plot], *, png: bool = True, svg: bool = True,
                 parallel: bool = True):
        self._keys = [p.key for p in plots]
        self._pool = None
        forkable = "fork" in multiprocessing.get_all_start_methods()
        if parallel and plots and forkable and (os.cpu_count() or 1) > 1:
            _PLOTS[:] = plots
            _FIGURES.clear()
            self._pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork"))
            indices = range(len(plots))
            self._png = [self._pool.submit(_png_task, i) for i in indices] if png else []
            self._svg = [self._pool.submit(_svg_task, i) for i in indices] if svg else []
            return
        figures = [build_figure(p) for p in plots]
        self._png = [_done(figure_png(f)) for f in figures] if png else []
        self._svg = [_done(figure_svg(f)) for f in figures] if svg else []

    def png(self, key: str) -> Future:
        """The future PNG of the plot ``key``."""
        return self._png[self._keys.index(key)]

    def svgs(self) -> dict[str, bytes]:
        """Every plot's SVG by key (waits for the worker)."""
        return {key: future.result() for key, future in zip(self._keys, self._svg)}

    def close(self) -> None:
        """Stop the worker (pending drawings are cancelled)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
            _PLOTS.clear()

    def __enter__(self) -> FigureJobs:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
