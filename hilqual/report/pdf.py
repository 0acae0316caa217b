"""``report.pdf``: the report page laid out for print by WeasyPrint, from the same HTML.

WeasyPrint (https://weasyprint.org) is a CSS layout engine for paged media: the PDF is the
HTML page of :mod:`hilqual.report.html` with its print style sheet (``print.css.j2``: A4,
page numbers, repeated table headers, no row or plot cut by a page break, no word broken
inside a cell), so both files say the same thing.  Text is real text in an embedded subset of
DejaVu Sans (≤, ≈, − and the other non-ASCII characters survive).  Plots are PNGs
(:mod:`hilqual.report.figures`, 150 dpi): WeasyPrint took about 4 s to lay out and draw the
SVGs of a full run's 37 plots, and 0.1 s to embed their PNGs.  A plot is a
:class:`PlotImage` in WeasyPrint's image cache: its size is known before its pixels, so the
page is laid out while the plots are still being drawn, and its PNG's compressed rows go into
the PDF as they are (PNG predictors, as WeasyPrint writes its own PNGs), not decoded and
compressed again.
WeasyPrint needs Pango (with HarfBuzz and fontconfig) from the system: on Debian
``libpango-1.0-0 libpangoft2-1.0-0 libharfbuzz0b libharfbuzz-subset0 libfontconfig1
libglib2.0-0 fonts-dejavu-core`` (``.ci/install-system-deps``).
"""

from __future__ import annotations

import hashlib
import logging
import struct
from concurrent.futures import Future
from pathlib import Path

from hilqual.errors import HilqualError

__all__ = ["render_pdf", "PdfUnavailable", "PlotImage", "png_rows"]

#: the URL scheme of a plot's ``<img>`` in the page the PDF is laid out from
PLOT_SCHEME = "hilqual-plot:"


class PdfUnavailable(HilqualError, RuntimeError):
    """WeasyPrint or the system libraries it needs are missing (the message says which)."""


def _weasyprint():
    try:
        import weasyprint
    except (ImportError, OSError) as exc:  # OSError: Pango not found by cffi
        raise PdfUnavailable(
            f"report.pdf needs WeasyPrint and Pango ({exc}); install the system packages "
            "with .ci/install-system-deps (Debian: libpango-1.0-0 libpangoft2-1.0-0 "
            "libharfbuzz0b libharfbuzz-subset0 fonts-dejavu-core)") from None
    return weasyprint


def png_rows(png: bytes) -> tuple[int, int, bytes]:
    """``(width [px], height [px], zlib stream of the filtered rows)`` of an 8-bit RGB PNG.

    The IDAT chunks of a PNG joined are what a PDF image with ``/FlateDecode`` and PNG
    predictors (``/Predictor 15``) reads (PDF 1.7, 7.4.4.4).

    Raises
    ------
    ValueError
        Not a PNG, or not 8-bit RGB without interlacing.
    """
    if png[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    pos, width, height, rows = 8, 0, 0, []
    while pos + 8 <= len(png):
        length, kind = struct.unpack(">I4s", png[pos:pos + 8])
        data = png[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, color, _, _, interlace = struct.unpack(">IIBBBBB", data)
            if (depth, color, interlace) != (8, 2, 0):
                raise ValueError("the PNG is not 8-bit RGB without interlacing")
        elif kind == b"IDAT":
            rows.append(data)
        elif kind == b"IEND":
            break
        pos += 12 + length
    if not width or not rows:
        raise ValueError("the PNG has no header or no image data")
    return width, height, b"".join(rows)


class PlotImage:
    """A plot for WeasyPrint's image cache: its shape now, its PNG when the PDF is drawn.

    WeasyPrint calls ``get_intrinsic_size`` while laying the page out, then ``draw`` (which
    registers the image with the page's stream) and ``get_x_object`` (the PDF image) while
    writing; the same three methods as its own raster images.
    """

    def __init__(self, key: str, width_in: float, height_in: float, png: Future):
        self.id = hashlib.md5(key.encode("utf-8"), usedforsecurity=False).hexdigest()
        self.width_in, self.height_in = width_in, height_in
        self._png = png

    def get_intrinsic_size(self, resolution, font_size):
        """``(width, height, ratio)`` in CSS px (96 per inch) at ``resolution`` [dppx]."""
        return (96.0 * self.width_in / resolution, 96.0 * self.height_in / resolution,
                self.width_in / self.height_in)

    def draw(self, stream, concrete_width, concrete_height, style):
        name = stream.add_image(self, style["image_rendering"] == "auto", 1)
        stream.transform(concrete_width, 0, 0, -concrete_height, 0, concrete_height)
        stream.draw_x_object(name)

    def get_x_object(self, interpolate, dpi_ratio):
        import pydyf

        width, height, rows = png_rows(self._png.result())
        return pydyf.Stream([rows], pydyf.Dictionary({
            "Type": "/XObject", "Subtype": "/Image", "Width": width, "Height": height,
            "ColorSpace": "/DeviceRGB", "BitsPerComponent": 8,
            "Interpolate": "true" if interpolate else "false", "Filter": "/FlateDecode",
            "DecodeParms": pydyf.Dictionary({"Predictor": 15, "Colors": 3,
                                             "Columns": width})}))

    def png_bytes(self) -> bytes:
        """The PNG (waits for it)."""
        return self._png.result()


def _fetcher(weasyprint, images: dict[str, PlotImage]):
    """WeasyPrint's fetcher, and a plot's PNG for a plot URL it did not find in the cache."""

    def fetch(url, *args, **kwargs):
        if url in images:
            return {"string": images[url].png_bytes(), "mime_type": "image/png"}
        return weasyprint.default_url_fetcher(url, *args, **kwargs)

    return fetch


def render_pdf(html: str, path: Path, images: dict[str, PlotImage] | None = None) -> Path:
    """Lay ``html`` (the report page) out as ``path``, written beside it and renamed.

    ``images``: the page's plot URLs (``hilqual-plot:KEY``) and their :class:`PlotImage`.

    Raises
    ------
    PdfUnavailable
        WeasyPrint or Pango is missing.
    """
    from hilqual.fileio import atomic_file

    weasyprint = _weasyprint()
    for name in ("weasyprint", "fontTools"):
        logging.getLogger(name).setLevel(logging.ERROR)
    images = dict(images or {})
    document = weasyprint.HTML(string=html, base_url=str(path.parent),
                               url_fetcher=_fetcher(weasyprint, images))
    # a unique temporary name beside path, fsynced, renamed: never a link placed at path
    with atomic_file(path, "wb") as handle:
        document.write_pdf(handle, cache=dict(images))
    return path
