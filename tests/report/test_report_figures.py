"""Each plot drawn once for both files: its PNG (report.pdf) and SVG (report.html), the same
bytes in the forked worker and here; the PNG rows the PDF embeds; report.html written when
the PDF cannot be."""

import io
import zlib

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from hilqual.report import plots
from hilqual.report.figures import PNG_DPI, FigureJobs, build_figure, figure_png, figure_svg
from hilqual.report.html import PLOT_WIDTH_IN, plot_svg
from hilqual.report.pdf import PlotImage, png_rows


def _plots():
    t = np.arange(0.0, 2.0, 1e-3)
    frame = pd.DataFrame({"time_s": t, "ref_pressure_a_pa": np.where(t > 1, 2e6, 1e6),
                          "pressure_a_pa": np.where(t > 1, 2.01e6, 1.0e6),
                          "valve_cmd_v": np.where(t > 0.5, 5.0, 6.0)})
    return [plots.time_trace(frame, f"P{n}-demo") for n in range(3)] + [
        plots.message_plot("none", "Nothing", "no trace recorded")]


def test_png_is_opaque_rgb_at_the_print_resolution():
    plot = _plots()[0]
    image = Image.open(io.BytesIO(figure_png(build_figure(plot))))
    assert image.format == "PNG" and image.mode == "RGB"
    # matplotlib's canvas truncates width x dpi to whole pixels: 1 px
    assert abs(image.width - PLOT_WIDTH_IN * PNG_DPI) <= 1
    assert abs(image.height - plot.height_in * PNG_DPI) <= 1
    assert np.asarray(image).min() < 100          # something is drawn on the white


def test_svg_after_png_is_the_plots_svg():
    """Drawing the PNG first leaves the SVG as plot_svg draws it alone."""
    plot = _plots()[0]
    fig = build_figure(plot)
    figure_png(fig)
    assert figure_svg(fig) == plot_svg(plot)


def test_worker_and_here_draw_the_same_bytes():
    many = _plots()
    with FigureJobs(many, parallel=True) as forked:
        forked_png = [forked.png(p.key).result() for p in many]
        forked_svg = forked.svgs()
    with FigureJobs(many, parallel=False) as here:
        assert [here.png(p.key).result() for p in many] == forked_png
        assert here.svgs() == forked_svg
    assert list(forked_svg) == [p.key for p in many]


def test_only_what_is_asked_is_drawn():
    with FigureJobs(_plots(), svg=False, parallel=False) as jobs:
        assert jobs.svgs() == {}
        assert jobs.png("none").result()[:4] == b"\x89PNG"


def test_png_rows_are_the_filtered_scanlines():
    png = figure_png(build_figure(_plots()[-1]))
    width, height, rows = png_rows(png)
    image = Image.open(io.BytesIO(png))
    assert (width, height) == image.size
    raw = zlib.decompress(rows)
    assert len(raw) == height * (1 + 3 * width)   # a filter byte, then RGB, per row


def test_png_rows_refuse_what_the_pdf_cannot_embed():
    rgba = io.BytesIO()
    Image.new("RGBA", (4, 3)).save(rgba, format="PNG")
    with pytest.raises(ValueError, match="8-bit RGB"):
        png_rows(rgba.getvalue())
    with pytest.raises(ValueError, match="not a PNG"):
        png_rows(b"GIF89a")


def test_plot_image_shape_before_pixels():
    from concurrent.futures import Future

    image = PlotImage("P1-trace", 8.6, 4.3, Future())   # never resolved: not needed here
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
