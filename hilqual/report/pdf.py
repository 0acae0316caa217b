"""``report.pdf``: the report page laid out for print by WeasyPrint, from the same HTML.

WeasyPrint (https://weasyprint.org) is a CSS layout engine for paged media: the PDF is the
HTML page of :mod:`hilqual.report.html` with its print style sheet (``print.css.j2``: A4,
page numbers, repeated table headers, no row or plot cut by a page break, no word broken
inside a cell), so both files say the same thing.  Text is real text in an embedded subset of
DejaVu Sans (≤, ≈, − and the other non-ASCII characters survive).  Plots are raster
images (:mod:`hilqual.report.figures`, 150 dpi): WeasyPrint took about 4 s to draw the SVGs
of a full run's 37 plots into the PDF.  A plot is a :class:`PlotImage` in WeasyPrint's image
cache: its size is known before its pixels, so the page is laid out while the plots are
still being drawn, and its zlib-compressed RGB rows go into the PDF as they are (a
``/FlateDecode`` image), not decoded and compressed again as WeasyPrint does with a PNG.
WeasyPrint needs Pango (with HarfBuzz and fontconfig) from the system: on Debian
``libpango-1.0-0 libpangoft2-1.0-0 libharfbuzz0b libharfbuzz-subset0 libfontconfig1
libglib2.0-0 fonts-dejavu-core`` (``.ci/install-system-deps``).  Without
``libharfbuzz-subset0`` WeasyPrint subsets the fonts with fontTools instead (the same PDF) and
warns that a future version will need the library: that warning is caught where WeasyPrint is
imported and said once, as a note naming the package (:func:`font_subset_note`).
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import sys
import warnings
from pathlib import Path
from typing import Callable, NamedTuple

from hilqual.errors import HilqualError

__all__ = ["render_pdf", "render_parts", "print_html", "weasyprint_module", "PdfUnavailable",
           "PlotImage", "Pixels", "PLOT_SCHEME", "font_subset_note"]

#: the URL scheme of a plot's ``<img>`` in the page the PDF is laid out from
PLOT_SCHEME = "hilqual-plot:"


class Pixels(NamedTuple):
    """A plot drawn for the PDF (:mod:`hilqual.report.figures`): ``width`` x ``height``
    [px], ``rows`` the zlib-compressed RGB bytes, top row first."""

    width: int
    height: int
    rows: bytes


class PdfUnavailable(HilqualError, RuntimeError):
    """WeasyPrint or the system libraries it needs are missing (the message says which)."""


#: WeasyPrint's DeprecationWarning when libharfbuzz-subset is not found (weasyprint.text.ffi)
_NO_HARFBUZZ_SUBSET = "HarfBuzz-Subset will be required"


def font_subset_note() -> str | None:
    """A note naming libharfbuzz-subset0 when WeasyPrint found no HarfBuzz-Subset, else None.

    Only meaningful once WeasyPrint was imported (by :func:`render_pdf`) or a PDF's parts
    were laid out by other processes (:mod:`hilqual.report.pdfparts`); None before.
    """
    from hilqual.report.pdfparts import FOUND

    ffi = sys.modules.get("weasyprint.text.ffi")
    missing = ffi is not None and getattr(ffi, "harfbuzz_subset", True) is None
    if not (missing or FOUND["subset_missing"]):
        return None
    return ("libharfbuzz-subset0 is not installed: WeasyPrint subsets report.pdf's fonts with "
            "fontTools (.ci/install-system-deps installs the library)")


@contextlib.contextmanager
def _sonames_only():
    """While WeasyPrint is imported on Linux, ``ctypes.util.find_library`` finds nothing.

    WeasyPrint opens each system library by a list of names (``libgobject-2.0-0``, ...,
    ``libgobject-2.0.so.0``); cffi asks ``find_library`` for every name it cannot open
    directly, which on Linux runs ``ldconfig``, ``gcc`` and ``ld`` as subprocesses -- about
    fifty for one import, a second of wall time on a busy machine.  The Linux sonames in
    those lists open directly, so the libraries found are the same; if the import fails
    this way it is tried again with the search (:func:`_weasyprint`)."""
    import ctypes.util

    search = ctypes.util.find_library
    ctypes.util.find_library = lambda name: None
    try:
        yield
    finally:
        ctypes.util.find_library = search


def _import_weasyprint():
    if sys.platform.startswith("linux") and "weasyprint" not in sys.modules:
        try:
            with _sonames_only():
                import weasyprint
            return weasyprint
        except (ImportError, OSError):
            for name in [n for n in sys.modules if n == "weasyprint" or
                         n.startswith("weasyprint.")]:
                del sys.modules[name]
    import weasyprint
    return weasyprint


def weasyprint_module():
    """The weasyprint module (PdfUnavailable when it or Pango is missing)."""
    return _weasyprint()


def _weasyprint():
    try:
        with warnings.catch_warnings():
            # the one warning of a missing optional library: said by font_subset_note, never
            # an error (every other warning keeps the caller's filters)
            warnings.filterwarnings("ignore", message=_NO_HARFBUZZ_SUBSET,
                                    category=DeprecationWarning)
            weasyprint = _import_weasyprint()
    except (ImportError, OSError) as exc:  # OSError: Pango not found by cffi
        raise PdfUnavailable(
            f"report.pdf needs WeasyPrint and Pango ({exc}); install the system packages "
            "with .ci/install-system-deps (Debian: libpango-1.0-0 libpangoft2-1.0-0 "
            "libharfbuzz0b libharfbuzz-subset0 fonts-dejavu-core)") from None
    for name in ("weasyprint", "fontTools"):
        logging.getLogger(name).setLevel(logging.ERROR)
    _remember_language_fallback()
    return weasyprint


def _remember_language_fallback() -> None:
    """Make ``pyphen.language_fallback`` remember its answers.

    WeasyPrint asks it for the page's language at every line it breaks (a full report: some
    thirteen thousand times, a tenth of a second), and each call lowercases the names of all
    of pyphen's dictionaries again; the dictionaries are fixed once pyphen is imported, so a
    remembered answer is the answer."""
    import functools

    import pyphen

    if not hasattr(pyphen.language_fallback, "cache_info"):
        pyphen.language_fallback = functools.lru_cache(maxsize=64)(pyphen.language_fallback)


class PlotImage:
    """A plot for WeasyPrint's image cache: its shape now, its pixels when the PDF is drawn.

    WeasyPrint calls ``get_intrinsic_size`` while laying the page out, then ``draw`` (which
    registers the image with the page's stream) and ``get_x_object`` (the PDF image) while
    writing; the same three methods as its own raster images.
    """

    def __init__(self, key: str, width_in: float, height_in: float, pixels: Callable):
        self.id = hashlib.md5(key.encode("utf-8"), usedforsecurity=False).hexdigest()
        self.width_in, self.height_in = width_in, height_in
        self._pixels = pixels   # () -> Pixels, may wait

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

        pixels = self._pixels()
        return pydyf.Stream([pixels.rows], pydyf.Dictionary({
            "Type": "/XObject", "Subtype": "/Image", "Width": pixels.width,
            "Height": pixels.height, "ColorSpace": "/DeviceRGB", "BitsPerComponent": 8,
            "Interpolate": "true" if interpolate else "false", "Filter": "/FlateDecode"}))


def print_html(html: str) -> str:
    """The page as WeasyPrint is given it.

    WeasyPrint draws <wbr> as its user-agent style sheet says, ``wbr::before { content:
    "\\200B" }``: the same zero-width space, typed in, is the same text and the same break
    opportunity without an element and a pseudo-element box each (a full report has over a
    thousand; they took a fifth of its layout time)."""
    return html.replace("<wbr>", "\u200b")


def render_parts(first: str, path: Path, images: dict, second,
                 laid_out: Callable[[], None] | None = None) -> Path:
    """report.pdf of a page cut in two (:mod:`hilqual.report.pdfparts`): the ``first`` half
    (a :func:`print_html` page) laid out here while ``second`` (a
    :class:`~hilqual.report.pdfparts.SecondHalf`) lays out the other, then joined and
    written beside ``path`` and renamed.

    Raises
    ------
    PdfUnavailable
        WeasyPrint or Pango is missing.
    hilqual.report.pdfparts.PartsFailed
        The halves could not be laid out apart (nothing is written).
    """
    from hilqual.fileio import atomic_file
    from hilqual.report.pdfparts import join_parts, layout_part

    weasyprint = _weasyprint()
    part = layout_part(weasyprint, first, str(path.parent), images, second.exchange, laid_out)
    joined = join_parts([part, second.result()])
    with atomic_file(path, "wb") as handle:
        handle.write(joined)
    return path


def render_pdf(html: str, path: Path, images: dict[str, PlotImage] | None = None,
               laid_out: Callable[[], None] | None = None) -> Path:
    """Lay ``html`` (the report page) out as ``path``, written beside it and renamed.

    ``images``: the page's plot URLs (``hilqual-plot:KEY``) and their :class:`PlotImage`;
    ``laid_out()`` is called between the layout and the drawing of the pages.

    Raises
    ------
    PdfUnavailable
        WeasyPrint or Pango is missing.
    """
    from hilqual.fileio import atomic_file
    from hilqual.report.pdfparts import paused_gc

    weasyprint = _weasyprint()
    with paused_gc():
        document = weasyprint.HTML(string=print_html(html), base_url=str(path.parent)).render(
            cache=dict(images or {}))
    if laid_out is not None:
        laid_out()
    # a unique temporary name beside path, fsynced, renamed: never a link placed at path
    with atomic_file(path, "wb") as handle, paused_gc():
        document.write_pdf(handle)
    return path
