"""Side-by-side comparison of run folders: ``compare.html`` and ``compare.pdf``.

``hilqual compare RUN_DIR RUN_DIR [...]``: two or more runs -- the motor
pair against the servo-valve rig first of all -- figure by figure, metric by metric, with
their verdicts and health, and each experiment's traces and frequency responses overlaid.
It reads what the runs wrote (results.json, traces, frequency-response files) and renders in
the report's style with the report's own pieces: its templates' style sheets, its plot
helpers, its HTML writer and WeasyPrint path (:mod:`hilqual.report.html`,
:mod:`hilqual.report.pdf`); nothing is simulated or evaluated.

Modules: :mod:`.content` (lining the runs up), :mod:`.plots` (overlays), :mod:`.tubes` (each
later run's traces in the tubes around the first run's).
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

__all__ = ["build_comparison", "render_comparison"]

def render_comparison(comparison, *, parallel: bool = True) -> str:
    """The comparison page (autoescaped HTML, plots inline as SVG data URIs)."""
    from hilqual import __version__
    from hilqual.compare.content import NOT_IN_RUN
    from hilqual.report.html import plot_svgs, svg_data_uri, template

    svgs = plot_svgs(comparison.all_plots(), parallel=parallel)
    images = {key: svg_data_uri(svg) for key, svg in svgs.items()}
    generated = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    return template("compare.html.j2").render(
        c=comparison, plots=comparison.plots, images=images, not_in_run=NOT_IN_RUN,
        version=__version__, generated_at=generated)


def build_comparison(run_dirs, out, *, html: bool = True, pdf: bool = True,
                     parallel: bool = True) -> list[Path]:
    """Compare ``run_dirs`` and write ``compare.html`` / ``compare.pdf`` into ``out``.

    Raises
    ------
    hilqual.errors.InputError
        Fewer than two run folders, one given twice, or one without a usable results.json.
    hilqual.report.pdf.PdfUnavailable
        ``pdf`` asked for and WeasyPrint or Pango missing (compare.html is written first).
    """
    from hilqual.compare.content import compare_runs
    from hilqual.compare.plots import experiment_plots
    from hilqual.compare.tubes import experiment_tubes
    from hilqual.report.html import write_pages

    comparison = compare_runs(run_dirs)
    for exp in comparison.experiments:
        comparison.plots[exp["id"]], exp["trace_problems"] = experiment_plots(
            exp["id"], comparison.runs)
        exp["tubes"] = experiment_tubes(exp["id"], comparison.runs)
        comparison.plots[exp["id"]] += exp["tubes"]["plots"]
    page = render_comparison(comparison, parallel=parallel)
    return write_pages(page, Path(out), "compare", html=html, pdf=pdf)
