"""Qualification reports of a run folder: ``report.html`` and ``report.pdf``.

``build_reports(run_dir)`` is what the suite runner calls after a run (and
``hilqual report RUN_DIR`` re-renders without simulating).  It reads only what the run wrote
-- results.json (schema 3 or 2; schema 1 folders render with what they have), the traces, the
frequency-response files -- plus the thesis figures' quotes and ``history.sqlite`` for trends,
and writes one HTML page and its PDF (the same page laid out by WeasyPrint).

Modules: :mod:`.run` (reading the run folder), :mod:`.verdicts` (the gate, the fidelity
score, criterion rows and margins), :mod:`.sections` (experiments and sweeps),
:mod:`.backhoe` (the real-backhoe records), :mod:`.content` (everything the report says),
:mod:`.plots` and :mod:`.series` (drawing), :mod:`.figures` (each plot drawn once, in a
worker process while the PDF is laid out), :mod:`.plotcache` (plots drawn before with the same
data, read back), :mod:`.html` and :mod:`.pdf` (the writers), :mod:`.sweep` (a sweep folder's
page).
"""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Callable

__all__ = ["build_reports", "pdf_processes"]


def build_reports(run_dir, *, html: bool = True, pdf: bool = True,
                  parallel: bool = True, cache: bool = True,
                  stage: Callable[[str], None] | None = None,
                  processes: list | None = None) -> list[Path]:
    """Write ``report.html`` and ``report.pdf`` into ``run_dir``; return their paths.

    Parameters
    ----------
    run_dir : str or Path
        A run folder with ``results.json``.
    html, pdf : bool, default True
        Which files to write (both come from the same page).
    parallel : bool, default True
        Draw the plots in a forked process while the PDF is laid out, and lay the PDF out in
        two halves at once (:mod:`hilqual.report.pdfparts`), where ``fork`` exists and there
        is more than one core: when every plot is in the plot cache, by two processes started
        before the run is read (report.html is written here meanwhile).
    cache : bool, default True
        Read the plots drawn before with the same data from the plot cache
        (:mod:`hilqual.report.plotcache`) and keep those drawn now in it.
    stage : callable, optional
        ``stage(text)`` is called before each step (reading, plots, layout, writing).
    processes : list, optional
        The PDF's two layout processes, started earlier by :func:`pdf_processes` (they have
        imported WeasyPrint meanwhile; the caller stops them); by default they are started
        here, before the run is read.

    Raises
    ------
    hilqual.errors.InputError
        No run folder, no or invalid results.json.  Everything else that cannot be read
        (a trace, a frequency-response file, the history) is shown in the report instead.
    hilqual.report.pdf.PdfUnavailable
        ``pdf`` asked for and WeasyPrint or Pango missing (report.html is written first).
    """
    stage = stage or (lambda text: None)
    run_dir = Path(run_dir)
    if processes is not None:
        return _build(run_dir, html, pdf, parallel, cache, stage,
                      processes if pdf and parallel else [])
    early = pdf_processes() if pdf and parallel else []
    try:
        return _build(run_dir, html, pdf, parallel, cache, stage, early)
    finally:
        for half in reversed(early):
            half.close()


def _build(run_dir: Path, html: bool, pdf: bool, parallel: bool, cache: bool, stage,
           early: list) -> list[Path]:
    from hilqual.report.content import build_content

    stage(f"reading {run_dir} (results.json, traces, history)")
    content = build_content(run_dir)
    plots = content.all_plots()
    page = _print_page(content, plots) if pdf else ""
    if early:
        done = _from_cache(content, page, plots, run_dir, html, cache, stage, early)
        if done is not None:
            return done
        for half in reversed(early):   # before another process is forked
            half.close()
    return _render(content, page, plots, run_dir, html, pdf, parallel, cache, stage)


def _render(content, page: str, plots, run_dir: Path, html: bool, pdf: bool, parallel: bool,
            cache: bool, stage) -> list[Path]:
    """Both files, the plots drawn (or read back) while the PDF is laid out."""
    from hilqual.report.figures import FigureJobs
    from hilqual.report.lazytrace import read_traces
    from hilqual.report.plotcache import PlotCache

    written = []
    if parallel:   # read once here, before the processes that draw are forked
        read_traces(plots)
    halves = _halves(page, plots, cache, run_dir, html) if pdf and parallel else None
    try:
        with FigureJobs(plots, pixels=pdf, svg=html, parallel=parallel,
                        cache=PlotCache() if cache else None,
                        pixels_elsewhere=halves[1] if halves else (),
                        svg_elsewhere=halves[3] if halves else ()) as jobs:
            stage(f"{len(plots)} plot{'' if len(plots) == 1 else 's'}: "
                  f"{jobs.to_draw} to draw here, the rest from the plot cache"
                  + (" or drawn with the PDF's second half" if halves else ""))
            try:
                if pdf:
                    written.append(_write_pdf(page, plots, jobs, run_dir / "report.pdf", stage,
                                              halves))
            finally:  # report.html also when the PDF cannot be made
                if html:
                    stage(f"writing {run_dir / 'report.html'}")
                    given = halves[2].svgs() if halves else {}
                    written.insert(0, _write_html(content, jobs.svgs(given),
                                                  run_dir / "report.html"))
    finally:
        if halves:
            halves[2].close()
    return written


def _from_cache(content, page: str, plots, run_dir: Path, html: bool, cache: bool, stage,
                early: list) -> list[Path] | None:
    """Both files when the plot cache has every plot's pixels: the page's two halves laid
    out by the ``early`` processes while report.html is written here.  None (nothing
    written, nothing started) when a plot's pixels are not in the cache."""
    from hilqual.fileio import atomic_file
    from hilqual.report import pdfparts
    from hilqual.report.figures import FigureJobs, cached_outputs
    from hilqual.report.pdf import PLOT_SCHEME, render_pdf
    from hilqual.report.plotcache import PlotCache

    cut = pdfparts.cut_page(page)
    pixels, svgs = cached_outputs(plots, PlotCache()) if cache and cut else ([None], [])
    if any(found is None for found in pixels):
        return None
    given = {p.key: found for p, found in zip(plots, pixels)}
    specs = [_specs([p for p in plots if f'src="{PLOT_SCHEME}{p.key}"' in half], given)
             for half in cut]
    path, written = run_dir / "report.pdf", []
    stage(f"{len(plots)} plot{'' if len(plots) == 1 else 's'}: all from the plot cache")
    stage(f"laying out {path} (WeasyPrint, in two halves at once)")

    def meanwhile() -> None:
        if html:
            stage(f"writing {run_dir / 'report.html'}")
            found = {p.key: svg for p, svg in zip(plots, svgs) if svg is not None}
            if len(found) < len(plots):
                with FigureJobs(plots, pixels=False, parallel=False, cache=PlotCache(),
                                svg_elsewhere=found) as jobs:
                    found = jobs.svgs(found)
            written.append(_write_html(content, found, run_dir / "report.html"))

    try:
        joined = pdfparts.render_in_children(early, list(cut), str(run_dir), specs, meanwhile)
    except pdfparts.PartsFailed as exc:
        stage(f"laying out {path} whole: {exc}")
        images = {url: image for given in specs for url, image in _given_images(given).items()}
        return written + [render_pdf(pdfparts.whole_page(page), path, images)]
    stage(f"writing {path}")
    with atomic_file(path, "wb") as handle:
        handle.write(joined)
    return written + [path]


def _print_page(content, plots) -> str:
    from hilqual.report.html import page_html
    from hilqual.report.pdf import PLOT_SCHEME, print_html

    return print_html(page_html(content, {p.key: f"{PLOT_SCHEME}{p.key}" for p in plots}))


def _images(plots, pixels) -> dict:
    """The page's plot URLs and their PlotImage, ``pixels(key)`` giving a plot's pixels."""
    from hilqual.report.html import PLOT_WIDTH_IN
    from hilqual.report.pdf import PLOT_SCHEME, PlotImage

    return {f"{PLOT_SCHEME}{p.key}": PlotImage(p.key, PLOT_WIDTH_IN, p.height_in,
                                               partial(pixels, p.key)) for p in plots}


def _two_processes() -> bool:
    import os

    from hilqual.report import pdfparts

    return pdfparts.forkable() and (os.cpu_count() or 1) > 1


def pdf_processes() -> list:
    """The two processes that lay the PDF's halves out when every plot is in the plot cache,
    started before the run is read, or before it is made (they import WeasyPrint meanwhile;
    each is stopped with its ``close()``); none on one core or without ``fork``.  Start them
    before any thread."""
    from hilqual.report import pdfparts
    from hilqual.report.pdf import weasyprint_module

    if not _two_processes():
        return []
    return [pdfparts.SecondHalf.early(weasyprint_module, _given_images) for _ in range(2)]


def _given_images(specs) -> dict:
    """The PlotImages of ``specs`` (url -> key, width [in], height [in], (width [px],
    height [px], zlib rows)): their pixels are given."""
    from hilqual.report.pdf import Pixels, PlotImage

    return {url: PlotImage(key, width, height, partial(Pixels, *pixels))
            for url, (key, width, height, pixels) in specs.items()}


def _specs(plots, pixels: dict) -> dict:
    """The :func:`_given_images` specs of ``plots``, their ``pixels`` by key."""
    from hilqual.report.figures import PLOT_WIDTH_IN
    from hilqual.report.pdf import PLOT_SCHEME

    return {f"{PLOT_SCHEME}{p.key}": (p.key, PLOT_WIDTH_IN, p.height_in, tuple(pixels[p.key]))
            for p in plots}


def _halves(page: str, plots, cache: bool, run_dir: Path, svg: bool = True):
    """(first half's page, the second half's plot keys, its SecondHalf process, the keys of
    the SVGs it draws) of the page cut in two, or None where it is laid out whole (one core,
    no fork, nowhere to cut).  With ``svg`` the second half's process draws some of its
    plots' SVGs too, each from the figure of its pixels."""
    from hilqual.report import pdfparts
    from hilqual.report.pdf import PLOT_SCHEME, PdfUnavailable, weasyprint_module

    cut = pdfparts.cut_page(page) if _two_processes() else None
    try:
        weasyprint = weasyprint_module() if cut else None
    except PdfUnavailable:   # raised where the PDF is written, after report.html
        return None
    if cut is None:
        return None
    keys = {p.key for p in plots if f'src="{PLOT_SCHEME}{p.key}"' in cut[1]}
    mine = [p for p in plots if p.key in keys]
    # the SVGs drawn there: as many as the first half has plots (the figure worker here
    # draws the first half's plots, then the second half's other SVGs, each from a figure
    # built again: the two sides' drawing about even)
    there = {p.key for p in mine[:len(plots) - len(mine)]} if svg else set()
    second = pdfparts.SecondHalf(weasyprint, cut[1], str(run_dir),
                                 _DrawnThere(mine, cache, there))
    return cut[0], keys, second, there


class _DrawnThere:
    """In the second half's process: its plots' pixels drawn or read back from the plot
    cache, and the SVGs of the plots ``svg`` (keys), each from the figure of its pixels."""

    def __init__(self, plots, cache: bool, svg: set):
        self._plots, self._cache, self._svg, self._jobs = plots, cache, svg, None

    def __call__(self) -> dict:
        from hilqual.report.figures import FigureJobs
        from hilqual.report.plotcache import PlotCache

        self._jobs = FigureJobs(self._plots, parallel=False,
                                cache=PlotCache() if self._cache else None,
                                svg_elsewhere={p.key for p in self._plots} - self._svg)
        return _images(self._plots, self._jobs.pixels)

    def svgs(self) -> dict:
        return self._jobs.drawn_svgs() if self._jobs is not None else {}


def _write_pdf(page: str, plots, jobs, path: Path, stage, halves) -> Path:
    """The PDF of the page with every plot's pixels (laid out while they are drawn): in two
    halves at once when ``halves`` (whole when that fails)."""
    from hilqual.report.pdf import render_parts, render_pdf
    from hilqual.report.pdfparts import PartsFailed, whole_page

    images = _images(plots, jobs.pixels)
    stage(f"laying out {path} (WeasyPrint{', in two halves at once' if halves else ''})")

    def laid_out() -> None:
        jobs.take_pixels()
        stage(f"writing {path}")

    if halves:
        try:
            return render_parts(halves[0], path, images, halves[2], laid_out=laid_out)
        except PartsFailed as exc:
            stage(f"laying out {path} whole: {exc}")
    return render_pdf(whole_page(page), path, images, laid_out=laid_out)


def _write_html(content, svgs: dict, path: Path) -> Path:
    """report.html with the plots' ``svgs`` (by key)."""
    from hilqual.report.html import render_page, write_text

    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text(path, render_page(content, svgs))
