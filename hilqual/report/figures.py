"""Each plot of a report drawn once: pixels for report.pdf, then SVG for report.html.

A plot's figure is built once (:attr:`Plot.draw`) and written twice: as RGB pixels at
:data:`PDF_DPI` for the PDF (WeasyPrint draws a raster image in a fraction of the time an
SVG of a few thousand elements takes) and as the slimmed SVG (:func:`slim_svg`) for the
page.  :class:`FigureJobs` does it in a forked worker process, every plot's pixels first
(the PDF waits for them), then every SVG, so the parent lays out the PDF meanwhile, and
draws itself what the worker has not started once it is free; without ``fork``, on one core
or with ``parallel=False`` everything is drawn here, in the same order.  Reports without a
PDF (compare, envelope) use it for their SVGs alone.  The bytes are the same either way (matplotlib's Agg and SVG writers are
deterministic with the report's ``svg.hashsalt``).
"""

from __future__ import annotations

import io
import multiprocessing
import os
import re
import struct
import zlib
from concurrent.futures import Future, ProcessPoolExecutor
from typing import TYPE_CHECKING

from hilqual.report.pdf import Pixels
from hilqual.report.plots import RC_PARAMS, Plot

if TYPE_CHECKING:   # matplotlib is imported where a plot is drawn
    from matplotlib.figure import Figure

__all__ = ["PLOT_WIDTH_IN", "PDF_DPI", "Pixels", "build_figure", "figure_pixels", "pixels_png",
           "figure_svg", "slim_svg", "FigureJobs", "cached_outputs"]

#: width of a plot on screen [in] (at 96 px/in about 830 px)
PLOT_WIDTH_IN = 8.6

#: resolution of the PDF's plots [1/in]: a plot 8.6 in wide printed 7.4 in wide on A4 is
#: about 175 dots per inch on paper, the 7 pt tick labels sharp at 100 % zoom
PDF_DPI = 150
#: zlib level of the plots' pixels (1: a tenth bigger than 6, in half the time)
ZLIB_LEVEL = 1


def build_figure(plot: Plot) -> Figure:
    """A new figure [``PLOT_WIDTH_IN`` x ``plot.height_in`` in] with ``plot`` drawn on it."""
    import matplotlib
    from matplotlib.figure import Figure

    with matplotlib.rc_context(RC_PARAMS):
        fig = Figure(figsize=(PLOT_WIDTH_IN, plot.height_in))
        plot.draw(fig)
    return fig


def figure_pixels(fig: Figure, dpi: float = PDF_DPI) -> Pixels:
    """``fig`` drawn by Agg at ``dpi`` [1/in]: opaque RGB rows, zlib-compressed.

    No alpha channel (the figure's background is white; a PDF image with alpha needs a
    second, soft-mask image) and no PNG filters: this is what a PDF image with
    ``/FlateDecode`` reads, and the fastest thing to make (Pillow's PNG encoder took a
    quarter of a plot's drawing time choosing row filters).
    """
    import matplotlib
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    with matplotlib.rc_context(RC_PARAMS):
        canvas = FigureCanvasAgg(fig)
        screen_dpi = fig.dpi
        fig.set_dpi(dpi)
        try:
            rgba, (width, height) = canvas.print_to_buffer()
        finally:
            fig.set_dpi(screen_dpi)
    rgb = np.frombuffer(rgba, np.uint8).reshape(height, width, 4)[:, :, :3]
    return Pixels(width, height, zlib.compress(rgb.tobytes(), ZLIB_LEVEL))


def pixels_png(pixels: Pixels) -> bytes:
    """``pixels`` as a PNG file."""
    from PIL import Image

    buf = io.BytesIO()
    Image.frombytes("RGB", (pixels.width, pixels.height), zlib.decompress(pixels.rows)).save(
        buf, format="PNG")
    return buf.getvalue()


def figure_svg(fig: Figure) -> bytes:
    """``fig`` as the report's slimmed SVG (:func:`slim_svg`)."""
    import matplotlib

    with matplotlib.rc_context(RC_PARAMS):
        buf = io.BytesIO()
        fig.savefig(buf, format="svg", metadata={"Date": None})
    return slim_svg(buf.getvalue())


_NAME_ONLY_GROUP = re.compile(r'^\s*<g id="[^"]*">\s*$')


def slim_svg(svg: bytes) -> bytes:
    """matplotlib's SVG without its ``<metadata>`` and the ``<g id=...>`` wrappers that only
    name an artist (about half the elements): the same drawing, which WeasyPrint lays out in
    about three quarters of the time.

    matplotlib writes one tag per line; the lines of a name-only group's start and end tags
    are dropped (a stack matches them).  Anything unexpected returns ``svg`` unchanged.
    """
    out, stack, in_metadata = [], [], False
    for line in svg.decode("utf-8").split("\n"):
        stripped = line.strip()
        if stripped == "<metadata>":
            in_metadata = True
        if in_metadata:
            in_metadata = stripped != "</metadata>"
            continue
        if stripped.startswith("<g") and not stripped.endswith("/>"):
            stack.append(bool(_NAME_ONLY_GROUP.match(line)))
            if stack[-1]:
                continue
        elif stripped == "</g>":
            if not stack:
                return svg
            if stack.pop():
                continue
        out.append(line)
    return svg if stack or in_metadata else "\n".join(out).encode("utf-8")


_PLOTS: list[Plot] = []        # the plots a forked worker draws (set before the fork)
_PRINTS: list = []             # their fingerprints (None: not cached)
_CACHE: list = [None]          # the PlotCache the worker writes into, or None
_FIGURES: dict[int, Figure] = {}   # in the worker: figures built for the pixels, kept for the SVG


def _figure(index: int) -> Figure:
    if index not in _FIGURES:
        _FIGURES[index] = build_figure(_PLOTS[index])
    return _FIGURES[index]


def _pixels_task(index: int) -> Pixels:
    pixels = figure_pixels(_figure(index))
    _keep(_CACHE[0], _PRINTS[index], pixels=pixels)
    return pixels


def _svg_task(index: int) -> bytes:
    svg = figure_svg(_figure(index))
    _FIGURES.pop(index, None)
    _keep(_CACHE[0], _PRINTS[index], svg=svg)
    return svg


def _keep(cache, key, *, pixels: Pixels | None = None, svg: bytes | None = None) -> None:
    """Put a plot's pixels (width, height, rows) or SVG into the plot cache, if any."""
    if cache is None:
        return
    if pixels is not None:
        cache.put(key, "pix", struct.pack("<II", pixels.width, pixels.height) + pixels.rows)
    if svg is not None:
        cache.put(key, "svg", svg)


def _cached_pixels(cache, key) -> Pixels | None:
    payload = cache.get(key, "pix")
    if payload is None or len(payload) < 8:
        return None
    return Pixels(*struct.unpack("<II", payload[:8]), payload[8:])


def _done(value) -> Future:
    future: Future = Future()
    future.set_result(value)
    return future


def _cached(plots, cache, pixels: list[bool], svg: list[bool]):
    """(fingerprints, cached pixels, cached SVGs) of ``plots``; None where not cached or not
    wanted (``pixels``, ``svg``: per plot)."""
    from hilqual.report.plotcache import drawing_version, fingerprint

    if cache is None:
        return [None] * len(plots), [None] * len(plots), [None] * len(plots)
    version = drawing_version((sorted(RC_PARAMS.items()), PLOT_WIDTH_IN, PDF_DPI, ZLIB_LEVEL))
    prints = [fingerprint(p, version) for p in plots]
    return (prints, [_cached_pixels(cache, k) if want else None
                     for k, want in zip(prints, pixels)],
            [cache.get(k, "svg") if want else None for k, want in zip(prints, svg)])


def cached_outputs(plots: list[Plot], cache) -> tuple[list[Pixels | None], list[bytes | None]]:
    """The :class:`Pixels` and SVGs of ``plots`` in the plot ``cache``, None where not
    there."""
    return _cached(plots, cache, [True] * len(plots), [True] * len(plots))[1:]


class FigureJobs:
    """The pixels and SVGs of ``plots``, drawn in a forked worker (or here): a context manager.

    ``pixels(key)`` waits for a plot's :class:`Pixels`, ``svgs()`` for every SVG; both, and
    ``take_pixels()``, draw here what the worker has not started.  With ``pixels=False`` or
    ``svg=False`` that output is not drawn.  The pixels of the plots ``pixels_elsewhere``
    (keys: another process draws them, the second half of the PDF's) are neither read nor
    drawn unless ``pixels(key)`` asks for them; the SVGs of ``svg_elsewhere`` (keys: drawn
    there with the pixels) are taken from what ``svgs(given)`` is given, else read from the
    cache or drawn here.  With a ``cache``
    (:class:`hilqual.report.plotcache.PlotCache`) a plot drawn before with the same data is
    read from it, and what is drawn is written into it.
    """

    def __init__(self, plots: list[Plot], *, pixels: bool = True, svg: bool = True,
                 parallel: bool = True, cache=None, pixels_elsewhere=(), svg_elsewhere=()):
        self._plots, self._keys, self._cache = list(plots), [p.key for p in plots], cache
        self._pool = None
        elsewhere, svg_there = set(pixels_elsewhere), set(svg_elsewhere)
        self._later = {i for i, key in enumerate(self._keys) if key in elsewhere} if pixels \
            else set()
        self._svg_later = {i for i, key in enumerate(self._keys) if key in svg_there} if svg \
            else set()
        wanted = [pixels and i not in self._later for i in range(len(plots))]
        self._prints, hit_pixels, hit_svg = _cached(
            self._plots, cache, wanted, [svg and i not in self._svg_later
                                         for i in range(len(plots))])
        self._pixels = [_done(h) if h is not None else None for h in hit_pixels] if pixels else []
        self._svg = [_done(h) if h is not None else None for h in hit_svg] if svg else []
        todo = [i for i in range(len(plots)) if (wanted[i] and self._pixels[i] is None)
                or (svg and i not in self._svg_later and self._svg[i] is None)]
        #: how many plots are drawn here or by this worker (not all read from the cache)
        self.to_draw = len(todo)
        forkable = "fork" in multiprocessing.get_all_start_methods()
        if parallel and todo and forkable and (os.cpu_count() or 1) > 1:
            self._start_worker()
            return
        for index in todo:
            self._draw_here(index, pixels=wanted[index] and self._pixels[index] is None,
                            svg=svg and index not in self._svg_later and self._svg[index] is None)

    def _start_worker(self) -> None:
        _PLOTS[:], _PRINTS[:], _CACHE[0] = self._plots, self._prints, self._cache
        _FIGURES.clear()
        self._pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork"))
        for outputs, task in ((self._pixels, _pixels_task), (self._svg, _svg_task)):
            for index, future in enumerate(outputs):
                if future is None and index not in (self._later if task is _pixels_task
                                                    else self._svg_later):
                    outputs[index] = self._pool.submit(task, index)

    def _draw_here(self, index: int, *, pixels: bool, svg: bool) -> None:
        figure = build_figure(self._plots[index])
        if pixels:
            self._pixels[index] = _done(figure_pixels(figure))
            _keep(self._cache, self._prints[index], pixels=self._pixels[index].result())
        if svg:
            self._svg[index] = _done(figure_svg(figure))
            _keep(self._cache, self._prints[index], svg=self._svg[index].result())

    def pixels(self, key: str) -> Pixels:
        """The :class:`Pixels` of the plot ``key`` (waits for the worker; one of
        ``pixels_elsewhere`` is read from the cache or drawn here)."""
        index = self._keys.index(key)
        if self._pixels[index] is None:
            cached = _cached_pixels(self._cache, self._prints[index]) if self._cache else None
            if cached is None:
                self._draw_here(index, pixels=True, svg=False)
            else:
                self._pixels[index] = _done(cached)
        return self._pixels[index].result()

    def take_pixels(self) -> None:
        """Draw here the pixels the worker has not started, the last plot first (the worker
        goes on from the first)."""
        for index in reversed(range(len(self._pixels))):
            if self._pixels[index] is not None and self._pixels[index].cancel():
                self._draw_here(index, pixels=True, svg=False)

    def svgs(self, given: dict[str, bytes] | None = None) -> dict[str, bytes]:
        """Every plot's SVG by key; those the worker has not started are drawn here, those of
        ``svg_elsewhere`` taken from ``given`` (by key) or read from the cache or drawn here."""
        given = given or {}
        for index in reversed(range(len(self._svg))):
            if self._svg[index] is None:
                self._svg[index] = self._elsewhere_svg(index, given.get(self._keys[index]))
            elif self._svg[index].cancel():
                self._draw_here(index, pixels=False, svg=True)
        return {key: future.result() for key, future in zip(self._keys, self._svg)}

    def drawn_svgs(self) -> dict[str, bytes]:
        """The SVGs drawn here or read from the cache so far (none of ``svg_elsewhere``)."""
        return {key: future.result() for key, future in zip(self._keys, self._svg)
                if future is not None and future.done() and not future.cancelled()}

    def _elsewhere_svg(self, index: int, svg: bytes | None) -> Future:
        if svg is None and self._cache is not None:
            svg = self._cache.get(self._prints[index], "svg")
        if svg is None:
            self._draw_here(index, pixels=False, svg=True)
            return self._svg[index]
        return _done(svg)

    def close(self) -> None:
        """Stop the worker (pending drawings are cancelled); prune the cache if it grew."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
            _PLOTS.clear()
            _PRINTS.clear()
            _CACHE[0] = None
        if self._cache is not None:
            self._cache.prune()

    def __enter__(self) -> FigureJobs:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
