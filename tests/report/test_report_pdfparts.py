"""report.pdf laid out in two halves at once and joined: the same pages, text, footers,
outline and links as one layout; a half that fails leaves the PDF to one layout."""

import re
import shutil
import subprocess

import pytest
from pypdf import PdfReader
from report_helpers import need

from hilqual.report import build_reports, pdfparts
from hilqual.report.pdfparts import cut_page, whole_page

PAGE = ('<!DOCTYPE html><html><head><style>p{}</style></head><body>\n<header>'
        '<h1>T</h1></header><main data-runid="r1"><h2 id="a">A</h2><p><a href="#b">to b</a>'
        '</p><section class="exp" id="b"><h3>B</h3><p><a href="#a">to a</a></p></section>'
        '</main></body></html>')


def test_cut_gives_two_whole_pages_with_placeholders_for_each_others_anchors():
    first, second = cut_page(PAGE)
    assert first.startswith("<!DOCTYPE html><html><head><style>") and "<h1>T</h1>" in first
    assert second.count('<main data-runid="r1">') == 1 and "<h1>" not in second
    assert first.endswith("</main></body></html>") and second.endswith("</main></body></html>")
    assert '<span id="b"></span>' in first and '<span id="a"></span>' in second
    assert 'id="b"><h3>' in second and 'id="b"><h3>' not in first


def test_the_whole_page_breaks_where_the_halves_meet():
    first, second = cut_page(PAGE)
    whole = whole_page(PAGE)
    at = whole.index('<div style="break-before: page"></div>')
    assert whole[:at] + whole[at + 38:] == PAGE and whole[at + 38:].startswith(
        '<section class="exp" id="b">')


def test_a_page_without_a_place_to_cut_is_not_cut():
    assert cut_page("<html><body><main><p>one</p></main></body></html>") is None
    assert cut_page("<html><body><p>no main</p></body></html>") is None


def _outline(reader):
    out = []

    def walk(items, depth):
        for item in items:
            if isinstance(item, list):
                walk(item, depth + 1)
            else:
                out.append((depth, item.title))
    walk(reader.outline, 0)
    return out


def _text(pdf):
    text = subprocess.run([need("pdftotext"), "-raw", str(pdf), "-"], capture_output=True,
                          text=True, check=True, timeout=60).stdout
    return re.sub(r"report rendered by .*? at \S+", "", text)


@pytest.fixture(scope="module")
def both(rendered_run, tmp_path_factory):
    """(laid out in halves, laid out whole) of the demo run, in one folder (the page names
    it)."""
    folder = tmp_path_factory.mktemp("both") / "run"
    shutil.copytree(rendered_run, folder)
    build_reports(folder, html=False, parallel=False)
    (folder / "report.pdf").rename(folder / "whole.pdf")
    build_reports(folder, html=False)
    return folder / "report.pdf", folder / "whole.pdf"


def test_halves_join_into_the_report_one_layout_gives(both):
    halves, whole = (PdfReader(p) for p in both)
    assert len(halves.pages) == len(whole.pages)
    assert _outline(halves) == _outline(whole) and len(_outline(whole)) > 10
    assert set(halves.named_destinations) == set(whole.named_destinations)
    words = [sorted(re.findall(r"\w+", _text(p))) for p in both]
    footer = ["hilqual", "qualification", "report", "run", "page", "of"]
    assert [w for w in words[0] if w not in footer and not w.isdigit()] == \
        [w for w in words[1] if w not in footer and not w.isdigit()]


def test_every_page_is_numbered_in_the_whole_and_every_link_resolves(both):
    reader = PdfReader(both[0])
    total = len(reader.pages)
    for n in range(1, total + 1):
        page = subprocess.run([need("pdftotext"), "-f", str(n), "-l", str(n), "-raw",
                               str(both[0]), "-"], capture_output=True, text=True,
                              check=True, timeout=60).stdout
        assert f"page {n} of {total}" in page, n
    names = reader.named_destinations
    links = [a.get_object() for p in reader.pages for a in p.get("/Annots") or []]
    internal = [a["/Dest"] for a in links if a.get("/Subtype") == "/Link" and "/Dest" in a]
    assert internal and all(str(d) in names for d in internal)


def test_a_second_half_that_fails_leaves_the_pdf_to_one_layout(rendered_run, tmp_path,
                                                                monkeypatch):
    folder = tmp_path / "run"
    shutil.copytree(rendered_run, folder)
    (folder / "report.pdf").unlink()

    def broken(weasyprint, html, base_url, images, conn):
        conn.send(("failed", "second half: a test broke it"))
        conn.close()

    monkeypatch.setattr(pdfparts, "_second_half", broken)
    said = []
    build_reports(folder, html=False, stage=said.append)
    assert any("whole: second half: a test broke it" in s for s in said), said
    assert len(PdfReader(folder / "report.pdf").pages) > 3


def _svgs(html_path):
    return re.findall(r'src="(data:image/svg\+xml;base64,[^"]+)"', html_path.read_text())


def test_the_halves_processes_give_the_svgs_and_pages_one_process_gives(rendered_run, tmp_path):
    """Drawn in the second half's process (no cache) or read back by the processes started
    before the run is read (every plot cached): report.html's plots are those one process
    draws, and the PDF has the same pages."""
    folder = tmp_path / "run"
    shutil.copytree(rendered_run, folder)
    build_reports(folder, cache=False, parallel=False)
    alone, pages = _svgs(folder / "report.html"), len(PdfReader(folder / "report.pdf").pages)
    build_reports(folder, cache=False)
    assert alone and _svgs(folder / "report.html") == alone
    build_reports(folder)   # fills the plot cache
    said = []
    build_reports(folder, stage=said.append)
    assert any("all from the plot cache" in s for s in said), said
    assert _svgs(folder / "report.html") == alone
    assert len(PdfReader(folder / "report.pdf").pages) == pages


def test_the_outline_is_weasyprints_own_tree():
    """The joined PDF's bookmark tree, made without importing WeasyPrint, is the tree its
    Document.make_bookmark_tree makes of the same pages (levels skipped, a closed entry)."""
    from weasyprint.document import Document

    marks = [[(1, "T", (0.0, 10.0), "open"), (3, "deep", (5.5, 20.25), "open")],
             [(2, "B", (1.0, 30.0), "closed"), (4, "C", (0.0, 40.0), "open"),
              (2, "D", (0.0, 50.5), "open"), (1, "E", (2.0, 60.0), "open")]]
    heights = [842.0, 800.25]
    parts = [pdfparts.PartLayout(b"", heights=[h], bookmarks=[m]) for h, m in zip(heights, marks)]
    pages = [type("Page", (), {"height": h, "bookmarks": m})() for h, m in zip(heights, marks)]
    document = type("Document", (), {"pages": pages})()
    assert pdfparts._outline(parts) == Document.make_bookmark_tree(document, 0.75,
                                                                   transform_pages=True)


def test_a_missing_harfbuzz_subset_where_the_halves_were_laid_out_is_said(monkeypatch):
    """The font note comes from the processes that laid the parts out when this one never
    imported WeasyPrint's text module with HarfBuzz-Subset missing."""
    import io

    from pypdf import PdfWriter

    from hilqual.report import pdf

    def blank() -> bytes:
        writer, out = PdfWriter(), io.BytesIO()
        writer.add_blank_page(595, 842)
        writer.write(out)
        return out.getvalue()

    monkeypatch.setitem(pdfparts.FOUND, "subset_missing", False)
    parts = [pdfparts.PartLayout(blank(), heights=[1122.0], bookmarks=[[]], anchors=[{}],
                                 subset_missing=missing) for missing in (False, True)]
    assert len(PdfReader(io.BytesIO(pdfparts.join_parts(parts))).pages) == 2
    assert "libharfbuzz-subset0" in pdf.font_subset_note()


def test_processes_started_before_the_run_lay_the_halves_out_and_stay_the_callers(
        rendered_run, tmp_path):
    """``build_reports(processes=pdf_processes())``: the processes started before the run
    was made lay the PDF out (the same pages as those started by build_reports itself) and
    are left to the caller, who stops them."""
    from hilqual.report import pdf_processes

    folder = tmp_path / "run"
    shutil.copytree(rendered_run, folder)
    build_reports(folder, html=False)   # every plot in the plot cache
    pages = len(PdfReader(folder / "report.pdf").pages)
    (folder / "report.pdf").unlink()
    processes = pdf_processes()
    try:
        assert len(processes) == 2
        said = []
        build_reports(folder, html=False, stage=said.append, processes=processes)
        assert any("in two halves at once" in s for s in said), said
        assert len(PdfReader(folder / "report.pdf").pages) == pages
    finally:
        for process in processes:
            process.close()
    assert not any(p._process.is_alive() for p in processes)
