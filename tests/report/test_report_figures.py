"""Each plot drawn once for both files: its pixels (report.pdf) and SVG (report.html), the
same bytes in the forked worker and here; report.html written when the PDF cannot be."""

import io
import zlib

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from hilqual.report import plots
from hilqual.report.figures import (PDF_DPI, FigureJobs, build_figure, figure_pixels,
                                     figure_svg, pixels_png)
from hilqual.report.html import PLOT_WIDTH_IN, plot_svg
from hilqual.report.pdf import PlotImage


def _plots():
    t = np.arange(0.0, 2.0, 1e-3)
    frame = pd.DataFrame({"time_s": t, "ref_pressure_a_pa": np.where(t > 1, 2e6, 1e6),
                          "pressure_a_pa": np.where(t > 1, 2.01e6, 1.0e6),
                          "valve_cmd_v": np.where(t > 0.5, 5.0, 6.0)})
    return [plots.time_trace(frame, f"P{n}-demo") for n in range(3)] + [
        plots.message_plot("none", "Nothing", "no trace recorded")]


def test_pixels_are_opaque_rgb_at_the_print_resolution():
    plot = _plots()[0]
    pixels = figure_pixels(build_figure(plot))
    # matplotlib's canvas truncates width x dpi to whole pixels: 1 px
    assert abs(pixels.width - PLOT_WIDTH_IN * PDF_DPI) <= 1
    assert abs(pixels.height - plot.height_in * PDF_DPI) <= 1
    rgb = np.frombuffer(zlib.decompress(pixels.rows), np.uint8)
    assert rgb.size == pixels.width * pixels.height * 3          # RGB, no alpha
    assert rgb.min() < 100 and np.median(rgb) == 255            # drawn on white
    image = Image.open(io.BytesIO(pixels_png(pixels)))
    assert image.mode == "RGB" and image.size == (pixels.width, pixels.height)


def test_svg_after_pixels_is_the_plots_svg():
    """Drawing the pixels first leaves the SVG as plot_svg draws it alone."""
    plot = _plots()[0]
    fig = build_figure(plot)
    figure_pixels(fig)
    assert figure_svg(fig) == plot_svg(plot)


def test_worker_and_here_draw_the_same_bytes():
    many = _plots()
    with FigureJobs(many, parallel=True) as forked:
        forked.take_pixels()
        forked_pixels = [forked.pixels(p.key) for p in many]
        forked_svg = forked.svgs()
    with FigureJobs(many, parallel=False) as here:
        assert [here.pixels(p.key) for p in many] == forked_pixels
        assert here.svgs() == forked_svg
    assert list(forked_svg) == [p.key for p in many]


def test_only_what_is_asked_is_drawn():
    with FigureJobs(_plots(), svg=False, parallel=False) as jobs:
        assert jobs.svgs() == {}
        assert jobs.pixels("none").width > 0


def test_plot_image_shape_before_pixels():
    def never():
        raise AssertionError("the layout asked for the pixels")

    image = PlotImage("P1-trace", 8.6, 4.3, never)
    width, height, ratio = image.get_intrinsic_size(1, 16)
    np.testing.assert_allclose((width, height, ratio), (8.6 * 96, 4.3 * 96, 2.0))


def test_html_written_when_the_pdf_cannot_be(rendered_run, tmp_path, monkeypatch):
    import shutil

    from hilqual.report import build_reports, pdf

    def missing():
        raise pdf.PdfUnavailable("report.pdf needs WeasyPrint and Pango (test)")

    run_dir = tmp_path / "run"
    shutil.copytree(rendered_run, run_dir)
    (run_dir / "report.html").unlink()
    (run_dir / "report.pdf").unlink()
    monkeypatch.setattr(pdf, "_weasyprint", missing)
    with pytest.raises(pdf.PdfUnavailable):
        build_reports(run_dir)
    assert (run_dir / "report.html").is_file() and not (run_dir / "report.pdf").exists()
