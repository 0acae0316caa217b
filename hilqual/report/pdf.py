"""``report.pdf``: the report page laid out for print by WeasyPrint, from the same HTML.

WeasyPrint (https://weasyprint.org) is a CSS layout engine for paged media: the PDF is the
HTML page of :mod:`hilqual.report.html` with its print style sheet (``print.css.j2``: A4,
page numbers, repeated table headers, no row or plot cut by a page break, no word broken
inside a cell), so both files say the same thing.  Text is real text in an embedded subset of
DejaVu Sans (≤, ≈, − and the other non-ASCII characters survive); plots stay vector (SVG).
WeasyPrint needs Pango (with HarfBuzz and fontconfig) from the system: on Debian
``libpango-1.0-0 libpangoft2-1.0-0 libharfbuzz0b libharfbuzz-subset0 libfontconfig1
libglib2.0-0 fonts-dejavu-core`` (``.ci/install-system-deps``).
"""

from __future__ import annotations

import logging
from pathlib import Path

from hilqual.errors import HilqualError

__all__ = ["render_pdf", "PdfUnavailable"]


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


def render_pdf(html: str, path: Path) -> Path:
    """Lay ``html`` (the report page) out as ``path``, written beside it and renamed.

    Raises
    ------
    PdfUnavailable
        WeasyPrint or Pango is missing.
    """
    import os
    import tempfile

    weasyprint = _weasyprint()
    for name in ("weasyprint", "fontTools"):
        logging.getLogger(name).setLevel(logging.ERROR)
    document = weasyprint.HTML(string=html, base_url=str(path.parent))
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        document.write_pdf(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
