"""Qualification reports of a run folder: ``report.html`` and ``report.pdf``.

``build_reports(run_dir)`` is what the suite runner calls after a run (and
``hilqual report RUN_DIR`` re-renders without simulating).  It reads only what the run wrote
-- results.json (schema 2; schema 1 folders render with what they have), the traces, the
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
        Draw the plots in a forked process while the PDF is laid out (where ``fork`` exists
        and there is more than one core).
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
    with FigureJobs(plots, pixels=pdf, svg=html, parallel=parallel,
                    cache=PlotCache() if cache else None) as jobs:
        stage(f"{len(plots)} plot{'' if len(plots) == 1 else 's'}: {jobs.to_draw} to draw, "
              f"{len(plots) - jobs.to_draw} from the plot cache")
        try:
            if pdf:
                written.append(_write_pdf(content, plots, jobs, run_dir / "report.pdf", stage))
        finally:  # report.html also when the PDF cannot be made
            if html:
                stage(f"writing {run_dir / 'report.html'}")
                written.insert(0, _write_html(content, jobs, run_dir / "report.html"))
    return written


def _write_pdf(content, plots, jobs, path: Path, stage) -> Path:
    """The PDF of the page with every plot's pixels (laid out while they are drawn)."""
    from hilqual.report.html import PLOT_WIDTH_IN, page_html
    from hilqual.report.pdf import PLOT_SCHEME, PlotImage, render_pdf

    images = {f"{PLOT_SCHEME}{p.key}": PlotImage(p.key, PLOT_WIDTH_IN, p.height_in,
                                                  partial(jobs.pixels, p.key)) for p in plots}
    page = page_html(content, {p.key: f"{PLOT_SCHEME}{p.key}" for p in plots})
    stage(f"laying out {path} (WeasyPrint)")

    def laid_out() -> None:
        jobs.take_pixels()
        stage(f"writing {path}")

    return render_pdf(page, path, images, laid_out=laid_out)


def _write_html(content, jobs, path: Path) -> Path:
    from hilqual.report.html import render_page, write_text

    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text(path, render_page(content, jobs.svgs()))
