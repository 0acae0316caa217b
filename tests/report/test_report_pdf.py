"""report.pdf, laid out by WeasyPrint from the same page: the gate on page 1, real text with
≤ ≈ − intact in an embedded font, no word broken inside a cell, every page rendering."""

import base64
import re
import subprocess

import pytest
from report_helpers import need

#: words of the page footer and the PDF's own text that the HTML body does not hold
_FOOTER = {"hilqual", "qualification", "report", "run", "page", "of"}


def _pdftotext(pdf, *args):
    return subprocess.run([need("pdftotext"), *args, str(pdf), "-"], capture_output=True,
                          text=True, check=True, timeout=60).stdout


def _words(text: str) -> set[str]:
    """Letters-and-digits tokens, lower case (``settling_time_s`` gives three: names may wrap
    at ``_``; headings are upper case by their style)."""
    return set(re.findall(r"[^\W_]+", text.lower()))


def _html_words(html: str) -> set[str]:
    """The words of the page's text and of its plots (their SVG text)."""
    words = _words(re.sub(r"<[^>]+>", " ", html.replace("<wbr>", "")))
    for uri in re.findall(r'src="data:image/svg\+xml;base64,([^"]+)"', html):
        svg = base64.b64decode(uri).decode("utf-8")
        words |= _words(" ".join(re.findall(r">([^<>]+)</text>", svg)))
    return {w for w in words}


def test_page_one_states_the_gate(rendered_run, tmp_path):
    page1 = _pdftotext(rendered_run / "report.pdf", "-f", "1", "-l", "1", "-layout")
    assert "GATE FAIL" in page1
    assert re.search(r"exit code\s+1\b", page1)
    for figure, exp in (("K3", "S1-speed-chirp"), ("Q1", "P3-pressure-steps"),
                        ("Q2", "C3-infinite-cylinder")):
        assert re.search(rf"{figure}\s+{exp}", page1), figure
    assert "H1 whole-record health" in page1 and "xfail" in page1
    assert "12.4 → 11.6" in page1
    assert "synthetic-baseline-0001" in page1
    need("pdftoppm")
    subprocess.run([need("pdftoppm"), "-f", "1", "-l", "1", "-r", "50", "-png",
                    str(rendered_run / "report.pdf"), str(tmp_path / "p")], check=True,
                   timeout=60)
    assert (tmp_path / "p-01.png").stat().st_size > 5000


def test_no_word_broken(rendered_run):
    """Every word of the PDF is a word of the page: a cell that broke "requirement" into
    "requireme" / "nt" would give two words the page does not have."""
    pdf_words = _words(_pdftotext(rendered_run / "report.pdf", "-raw"))
    html = (rendered_run / "report.html").read_text(encoding="utf-8")
    strange = pdf_words - _html_words(html) - _FOOTER
    assert not strange, sorted(strange)[:40]


def test_non_ascii_survives(rendered_run):
    text = _pdftotext(rendered_run / "report.pdf")
    for char in ("≤", "≈", "−", "≥", "…", "→", "·", "°"):
        assert char in text, char
    fonts = subprocess.run([need("pdffonts"), str(rendered_run / "report.pdf")],
                           capture_output=True, text=True, check=True).stdout
    assert "DejaVu" in fonts
    for line in fonts.splitlines()[2:]:
        assert re.search(r"\byes\s+yes\b", line), line   # embedded, subset


def test_every_experiment_and_section(rendered_run):
    import json

    text = _pdftotext(rendered_run / "report.pdf")
    flat = re.sub(r"\s+", " ", text)
    results = json.loads((rendered_run / "results.json").read_text())
    for exp in results["experiments"]:
        assert exp["id"] in flat, exp["id"]
    for section in ("Verdicts", "Configuration read back", "Rig parameters", "Citations",
                    "Emulation against the real backhoe", "Trends over the runs", "SYNTHETIC",
                    "Fig. 34", "p. 55", "Driscoll 2005"):
        assert section in flat, section


def test_every_page_renders(rendered_run, tmp_path):
    info = subprocess.run([need("pdfinfo"), str(rendered_run / "report.pdf")],
                          capture_output=True, text=True, check=True).stdout
    pages = int(re.search(r"^Pages:\s+(\d+)", info, re.M).group(1))
    assert pages >= 5
    assert "A4" in info or re.search(r"595\.\d* x 841\.\d*", info)
    subprocess.run([need("pdftoppm"), "-r", "30", "-png", str(rendered_run / "report.pdf"),
                    str(tmp_path / "page")], check=True, timeout=120, capture_output=True)
    rendered = sorted(tmp_path.glob("page-*.png"))
    assert len(rendered) == pages
    assert all(p.stat().st_size > 1000 for p in rendered)


def test_page_numbers(rendered_run):
    pages = _pdftotext(rendered_run / "report.pdf", "-layout").split("\f")[:-1]
    for n, page in enumerate(pages, start=1):
        assert f"page {n} of {len(pages)}" in page


def test_long_table_repeats_its_header_and_cuts_no_row(rendered_run, tmp_path):
    """A verdict table over three pages: each page starts with the column names, then a
    whole row (its figure id first), never the rest of a row cut by the page break."""
    import json

    from hilqual.report import build_reports

    doc = json.loads((rendered_run / "results.json").read_text())
    exp = doc["experiments"][0]
    exp["criteria"] = [dict(c, figure=f"P{n}") for n in range(90) for c in exp["criteria"][:1]]
    doc["experiments"] = [dict(exp, trace=None, frequency_responses=[])]
    (tmp_path / "results.json").write_text(json.dumps(doc))
    build_reports(tmp_path)
    pages = _pdftotext(tmp_path / "report.pdf", "-layout").split("\f")[:-1]
    header = re.compile(r"^\s*figure\s+experiment\s+metric\s+measured\s+expected\s+kind", re.M)
    spanned = [p for p in pages if re.search(r"^\s*P\d+\s+P3-pressure-", p, re.M)]
    assert len(spanned) >= 3
    for page in spanned:
        found = header.search(page)
        assert found, page[:400]
        first_row = next(line for line in page[found.end():].splitlines()[1:] if line.strip())
        assert re.match(r"^\s*P\d+\s+P3-pressure-", first_row), first_row


def test_broken_words_would_be_found(tmp_path):
    """The check of test_no_word_broken finds a word a narrow cell breaks."""
    from hilqual.report.pdf import _weasyprint

    need("pdftotext")
    weasyprint = _weasyprint()
    html = ('<table style="width: 14mm"><tr><td style="word-break: break-all">'
            "requirement configuration</td></tr></table>")
    weasyprint.HTML(string=html).write_pdf(tmp_path / "narrow.pdf")
    pdf_words = _words(_pdftotext(tmp_path / "narrow.pdf", "-raw"))
    assert pdf_words - _html_words(html)


def test_every_plot_is_an_image(rendered_run):
    """Each plot of the page is one RGB image of the PDF (no soft mask), at least 150 dots
    per inch on paper (the 7 pt tick labels readable at 100 %), in the page's order."""
    html = (rendered_run / "report.html").read_text(encoding="utf-8")
    plots = re.findall(r'<img class="plot-img"', html)
    listing = subprocess.run([need("pdfimages"), "-list", str(rendered_run / "report.pdf")],
                             capture_output=True, text=True, check=True).stdout
    rows = [line.split() for line in listing.splitlines()[2:]]
    assert len(rows) == len(plots) > 5
    assert all(row[2] == "image" and row[5] == "rgb" for row in rows)   # no smask rows
    assert all(int(row[12]) >= 150 for row in rows), rows                 # x-ppi
    assert [int(row[0]) for row in rows] == sorted(int(row[0]) for row in rows)


def test_plot_images_are_the_drawn_pngs(rendered_run, tmp_path):
    """The PDF's first image is, pixel for pixel, what figures.figure_pixels draws."""
    import numpy as np
    from PIL import Image

    from hilqual.report.content import build_content
    from hilqual.report.figures import build_figure, figure_pixels, pixels_png

    content = build_content(rendered_run)
    first = content.all_plots()[0]
    png = pixels_png(figure_pixels(build_figure(first)))
    drawn = np.asarray(Image.open(__import__("io").BytesIO(png)))
    subprocess.run([need("pdfimages"), "-f", "1", "-l", "99", "-png",
                    str(rendered_run / "report.pdf"), str(tmp_path / "img")], check=True,
                   timeout=120, capture_output=True)
    embedded = np.asarray(Image.open(sorted(tmp_path.glob("img-*.png"))[0]).convert("RGB"))
    np.testing.assert_array_equal(embedded, drawn)   # lossless: the same bytes of pixels


def test_hostile_text_in_pdf_is_text(hostile_run):
    text = re.sub(r"\s+", " ", _pdftotext(hostile_run / "report.pdf"))
    assert '<script>alert("x")</script>' in text
    assert "{{ 7*7 }}" in text


@pytest.mark.parametrize("missing", ["weasyprint"])
def test_missing_weasyprint_is_said(rendered_run, monkeypatch, missing, tmp_path):
    import builtins
    import shutil

    from hilqual.report.pdf import PdfUnavailable, render_pdf

    real_import = builtins.__import__

    def refuse(name, *args, **kwargs):
        if name == missing:
            raise OSError("cannot load library 'pango-1.0-0'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", refuse)
    with pytest.raises(PdfUnavailable, match="install-system-deps.*libpango"):
        render_pdf("<p>x</p>", tmp_path / "report.pdf")
    assert not list(tmp_path.iterdir())
    shutil.rmtree(tmp_path, ignore_errors=True)



@pytest.fixture
def fake_weasyprint(tmp_path, monkeypatch):
    """A folder put first on sys.path for a stand-in ``weasyprint``; the real modules are
    back in sys.modules afterwards."""
    import sys

    saved = {n: m for n, m in sys.modules.items() if n.split(".")[0] == "weasyprint"}
    for name in saved:
        del sys.modules[name]
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    for name in [n for n in sys.modules if n.split(".")[0] == "weasyprint"]:
        del sys.modules[name]
    sys.modules.update(saved)


def test_a_missing_harfbuzz_subset_is_a_note_not_an_error(fake_weasyprint):
    """WeasyPrint's DeprecationWarning when libharfbuzz-subset0 is missing never becomes an
    error (the tests turn warnings into errors), and the note names the package."""
    import types
    import warnings

    from hilqual.report import pdf

    package = fake_weasyprint / "weasyprint"
    (package / "text").mkdir(parents=True)
    (package / "__init__.py").write_text("from weasyprint.text import ffi\n")
    (package / "text" / "__init__.py").write_text("")
    (package / "text" / "ffi.py").write_text(
        "import warnings\nharfbuzz_subset = None\nwarnings.warn('HarfBuzz-Subset will be "
        "required by future versions of WeasyPrint.', category=DeprecationWarning)\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        module = pdf._weasyprint()
    assert isinstance(module, types.ModuleType)
    assert module.__file__.startswith(str(fake_weasyprint))
    assert "libharfbuzz-subset0" in pdf.font_subset_note()


def test_other_warnings_at_import_still_raise(fake_weasyprint):
    import warnings

    from hilqual.report import pdf

    (fake_weasyprint / "weasyprint.py").write_text(
        "import warnings\nwarnings.warn('something else', category=DeprecationWarning)\n")
    with warnings.catch_warnings(), pytest.raises(DeprecationWarning, match="something else"):
        warnings.simplefilter("error")
        pdf._weasyprint()


def test_a_long_expected_band_breaks_at_its_name_parts_not_in_a_number():
    """``> 1 × C1:torque_noise_share_pct`` wraps inside its column of report.pdf's verdict
    table (after ``:`` and ``_``), never inside ``0.0375``."""
    from hilqual.report.html import breakable

    assert str(breakable("> 1 × C1:torque_noise_share_pct (= 77.21)")) == \
        "&gt; 1 × C1:<wbr>torque_<wbr>noise_<wbr>share_<wbr>pct (= 77.21)"
    assert "<wbr>" not in str(breakable("≈ 0.05 s (0.0375 … 0.0625)"))
    assert str(breakable("decreasing along environment.inertia")).endswith(
        "environment.<wbr>inertia")


def test_the_page_language_is_looked_up_once_per_process():
    """WeasyPrint asks pyphen for the page's language at every line it breaks: once
    WeasyPrint is loaded, the answers are remembered, and they are pyphen's own."""
    import pyphen

    from hilqual.report import pdf

    pdf._remember_language_fallback()
    pdf._remember_language_fallback()   # wrapped once, not twice
    lookup = pyphen.language_fallback
    original = lookup.__wrapped__
    assert not hasattr(original, "__wrapped__")
    for language in ("en", "en-US", "de_CH", "xx-unknown"):
        assert lookup(language) == original(language)
    assert lookup("en") == lookup("en") and lookup.cache_info().hits >= 1
