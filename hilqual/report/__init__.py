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

__all__ = ["build_reports"]


def build_reports(run_dir, *, html: bool = True, pdf: bool = True,
                  parallel: bool = True, cache: bool = True,
                  stage: Callable[[str], None] | None = None) -> list[Path]:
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
        is more than one core.
    cache : bool, default True
        Read the plots drawn before with the same data from the plot cache
        (:mod:`hilqual.report.plotcache`) and keep those drawn now in it.
    stage : callable, optional
        ``stage(text)`` is called before each step (reading, plots, layout, writing).

    Raises
    ------
    hilqual.errors.InputError
        No run folder, no or invalid results.json.  Everything else that cannot be read
        (a trace, a frequency-response file, the history) is shown in the report instead.
    hilqual.report.pdf.PdfUnavailable
        ``pdf`` asked for and WeasyPrint or Pango missing (report.html is written first).
    """
    from hilqual.report.content import build_content
    from hilqual.report.figures import FigureJobs
    from hilqual.report.plotcache import PlotCache

    stage = stage or (lambda text: None)
    run_dir = Path(run_dir)
    stage(f"reading {run_dir} (results.json, traces, history)")
    content = build_content(run_dir)
    plots = content.all_plots()
    written = []
    page = _print_page(content, plots) if pdf else ""
    halves = _halves(page, plots, cache, run_dir) if pdf and parallel else None
    try:
        with FigureJobs(plots, pixels=pdf, svg=html, parallel=parallel,
                        cache=PlotCache() if cache else None,
                        pixels_elsewhere=halves[1] if halves else ()) as jobs:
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
                    written.insert(0, _write_html(content, jobs, run_dir / "report.html"))
    finally:
        if halves:
            halves[2].close()
    return written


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


def _halves(page: str, plots, cache: bool, run_dir: Path):
    """(first half's page, the second half's plot keys, its SecondHalf process) of the page
    cut in two, or None where it is laid out whole (one core, no fork, nowhere to cut)."""
    import os

    from hilqual.report import pdfparts
    from hilqual.report.pdf import PLOT_SCHEME, PdfUnavailable, weasyprint_module

    cut = pdfparts.cut_page(page) if pdfparts.forkable() and (os.cpu_count() or 1) > 1 \
        else None
    try:
        weasyprint = weasyprint_module() if cut else None
    except PdfUnavailable:   # raised where the PDF is written, after report.html
        return None
    if cut is None:
        return None
    keys = {p.key for p in plots if f'src="{PLOT_SCHEME}{p.key}"' in cut[1]}
    mine = [p for p in plots if p.key in keys]

    def images() -> dict:   # in the second half's process
        from hilqual.report.figures import FigureJobs
        from hilqual.report.plotcache import PlotCache

        jobs = FigureJobs(mine, svg=False, parallel=False, cache=PlotCache() if cache else None)
        return _images(mine, jobs.pixels)

    second = pdfparts.SecondHalf(weasyprint, cut[1], str(run_dir), images)
    return cut[0], keys, second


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


def _write_html(content, jobs, path: Path) -> Path:
    from hilqual.report.html import render_page, write_text

    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text(path, render_page(content, jobs.svgs()))
