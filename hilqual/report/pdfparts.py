"""report.pdf laid out in two processes: the page cut in two, each half laid out by
WeasyPrint at the same time, the halves joined into one PDF.

WeasyPrint lays a document out one page after the other in one thread (a full run's 51
pages: about four fifths of ``hilqual report``'s time once its plots are cached).  Two
halves of the page are two documents, laid out side by side on two cores: the page is cut
before the experiment section or heading that splits its elements and text most evenly
(:func:`cut_page`), the second half is laid out by a forked process while this one lays out
the first (or, every plot cached, both halves by two processes forked before the run was read,
which import WeasyPrint meanwhile: :func:`render_in_children`), and :func:`join_parts` makes
one PDF of the two (pypdf).  What a single layout
gives that two would not is made whole:

- page numbers: each half, when its pages are made and before their footers are, sends its
  page count to the other and numbers its footers in the whole ("page n of N"): a wrapper of
  WeasyPrint's ``make_margin_boxes`` (:func:`numbered_footers`) adds the first half's pages
  to the page counter and sets the ``pages`` counter;
- links: an anchor a half links to that the other half holds gets an empty placeholder
  element in the linking half (WeasyPrint drops a link to a missing anchor), and the joined
  PDF's named destinations are the halves' real anchors only;
- the outline (bookmarks): made by WeasyPrint's own rule from both halves' headings in
  order, so the second half's experiments stay under "Experiments".

The second half starts on a page of its own, and the page laid out whole gets a page break
there (:func:`whole_page`): the same pages either way.  Anything that fails here -- no ``fork``, a
WeasyPrint without the hook, the other process gone -- is raised as :class:`PartsFailed`,
and the caller lays the whole page out in one process instead.
"""

from __future__ import annotations

import gc
import io
import itertools
import multiprocessing
import re
import sys
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Callable

__all__ = ["cut_page", "whole_page", "PartLayout", "numbered_footers", "layout_part", "join_parts",
           "PartsFailed", "forkable", "SecondHalf", "paused_gc", "render_in_children"]

#: the CSS px -> PDF pt scale WeasyPrint writes pages with (zoom 1)
_SCALE = 0.75
_TAG = re.compile(r"<[a-z]")
_MARKUP = re.compile(r"<[^>]*>")
_TEXT_PER_TAG = 40
_CUT = re.compile(r'<section class="exp"|<h2 id="')
_ID = re.compile(r'\bid="([^"]*)"')
_HREF = re.compile(r'\bhref="#([^"]*)"')


class PartsFailed(RuntimeError):
    """The two-process layout could not be done (the caller lays the page out whole)."""


def forkable() -> bool:
    """Whether this platform forks (the second half inherits the page and the plots)."""
    return "fork" in multiprocessing.get_all_start_methods()


def _cut_at(page: str):
    """(``<main ...>`` match, ``</main>`` index, ``<body>`` index, cut index) or None."""
    main, end = re.search(r"<main\b[^>]*>", page), page.rfind("</main>")
    body = page.find("<body>")
    if main is None or end < main.end() or body < 0:
        return None
    inner = page[main.end():end]
    cuts = [m.start() for m in _CUT.finditer(inner)]
    if not cuts:
        return None
    bounds = [0, *cuts, len(inner)]
    before = list(itertools.accumulate(_weight(inner[a:b]) for a, b in zip(bounds, bounds[1:])))
    n = min(range(len(cuts)), key=lambda i: abs(2 * before[i] - before[-1]))
    return main, end, body, main.end() + cuts[n]


def _weight(html: str) -> float:
    """What laying ``html`` out costs, roughly: its elements and, at one per
    :data:`_TEXT_PER_TAG` characters, its text (a page of table cells or of text costs more
    than a page of images)."""
    return len(_TAG.findall(html)) + len(_MARKUP.sub("", html)) / _TEXT_PER_TAG


def whole_page(page: str) -> str:
    """The page to lay out in one process: a page break where :func:`cut_page` cuts, so one
    layout gives the pages the two halves give."""
    found = _cut_at(page)
    if found is None:
        return page
    cut = found[3]
    return page[:cut] + '<div style="break-before: page"></div>' + page[cut:]


def cut_page(page: str) -> tuple[str, str] | None:
    """The report page as two HTML documents, or None when it has no place to cut.

    The cut is before the ``<section class="exp">`` or ``<h2 id=...>`` inside ``<main>``
    that leaves about as much on each side (:func:`_weight`: WeasyPrint's time goes with it).
    Both halves carry the page's head (its style sheets) and a ``<main>`` with the same
    attributes; each gets placeholders for the anchors of the other that it links to.
    """
    found = _cut_at(page)
    if found is None:
        return None
    main, end, body, cut = found
    first, second = page[main.end():cut], page[cut:end]
    head = page[:body + len("<body>")] + "\n" + main.group(0)
    return (page[:cut] + _placeholders(first, second) + page[end:],
            head + _placeholders(second, first) + page[cut:])


def _placeholders(linking: str, other: str) -> str:
    here = set(_ID.findall(linking))
    wanted = sorted((set(_HREF.findall(linking)) - here) & set(_ID.findall(other)))
    return "".join(f'<span id="{name}"></span>' for name in wanted)


@dataclass
class PartLayout:
    """One half laid out and written: its PDF, and what joining needs of its pages."""

    pdf: bytes
    heights: list[float] = field(default_factory=list)     # CSS px
    bookmarks: list[list] = field(default_factory=list)    # per page: WeasyPrint's tuples
    anchors: list[dict] = field(default_factory=list)      # per page: name -> (x1, y1, x2, y2) px
    placeholders: frozenset = frozenset()
    svgs: dict = field(default_factory=dict)               # plot key -> SVG drawn there
    subset_missing: bool = False   # the WeasyPrint that laid it out found no HarfBuzz-Subset

    @property
    def pages(self) -> int:
        return len(self.heights)


@contextmanager
def paused_gc():
    """No cyclic garbage collection while this is open (WeasyPrint's boxes are millions of
    young objects, freed by their reference counts; the collector's passes over them took a
    quarter of a layout's time, and what it found was a few thousand objects)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


@contextmanager
def numbered_footers(exchange: Callable[[int], tuple[int, int]]):
    """While this is open, WeasyPrint numbers a document's footers in the whole report.

    ``exchange(pages)`` is called once, with this half's page count, when its pages are made
    and before their margin boxes are; it returns ``(pages before this half, pages in
    all)``.  Raises PartsFailed when this WeasyPrint has no such hook."""
    try:
        import weasyprint.layout as layout
        original = layout.make_margin_boxes
    except (ImportError, AttributeError) as exc:
        raise PartsFailed(f"WeasyPrint has no make_margin_boxes hook ({exc})") from None
    known: list[tuple[int, int]] = []

    def make_margin_boxes(context, page, state):
        if not known:
            known.append(exchange(len(context.page_maker) - 1))
        before, total = known[0]
        quote_depth, counters, scopes, groups = state
        counters = {**counters, "page": [counters["page"][0] + before], "pages": [total]}
        return original(context, page, (quote_depth, counters, scopes, groups))

    layout.make_margin_boxes = make_margin_boxes
    try:
        yield
    finally:
        layout.make_margin_boxes = original


def layout_part(weasyprint, html: str, base_url: str, images: dict, exchange,
                laid_out: Callable[[], None] | None = None) -> PartLayout:
    """Lay one half out (footers numbered through ``exchange``) and write its PDF."""
    with numbered_footers(exchange), paused_gc():
        document = weasyprint.HTML(string=html, base_url=base_url).render(cache=dict(images))
    if laid_out is not None:
        laid_out()
    placeholders = frozenset(re.findall(r'<span id="([^"]*)"></span>', html))
    with paused_gc():
        pdf = document.write_pdf()
    return PartLayout(pdf, [p.height for p in document.pages],
                      [list(p.bookmarks) for p in document.pages],
                      [dict(p.anchors) for p in document.pages], placeholders,
                      subset_missing=_subset_missing())


#: ``subset_missing``: a process that laid a part out found no HarfBuzz-Subset (read by
#: :func:`hilqual.report.pdf.font_subset_note` where WeasyPrint was not imported)
FOUND = {"subset_missing": False}


def _subset_missing() -> bool:
    ffi = sys.modules.get("weasyprint.text.ffi")
    return ffi is not None and getattr(ffi, "harfbuzz_subset", True) is None


def _outline(parts: list[PartLayout]) -> list:
    """WeasyPrint's own bookmark tree (``Document.make_bookmark_tree`` with
    ``transform_pages``, its ``anchors.make_page_bookmark_tree`` rule, the same arithmetic)
    over the pages of every part, in PDF coordinates, made here without importing WeasyPrint:
    ``(label, (page, x, y), children, state)`` subtrees."""
    root: list = []
    skipped, last_by_depth, previous = [], [root], 0
    pages = [(h, b) for part in parts for h, b in zip(part.heights, part.bookmarks)]
    for number, (height, bookmarks) in enumerate(pages):
        for level, label, (x, y), state in bookmarks:
            if level > previous:   # e.g. an <h2> after an <h4>... skips levels
                skipped.append(level - previous - 1)
            else:
                temp = level
                while temp < previous:
                    temp += 1 + skipped.pop()
                if temp > previous:
                    skipped.append(temp - previous - 1)
            previous = level
            depth = level - sum(skipped)
            children: list = []
            point = (sum([x * _SCALE, y * 0, 0]), sum([x * 0, y * -_SCALE, height * _SCALE]))
            last_by_depth[depth - 1].append((label, (number, *point), children, state))
            del last_by_depth[depth:]
            last_by_depth.append(children)
    return root


def _destinations(parts: list[PartLayout]) -> list[tuple[str, int, float, float]]:
    """(name, page index, x, y) [pt, PDF] of every real anchor, sorted by name."""
    out, offset = {}, 0
    for part in parts:
        for index, (height, anchors) in enumerate(zip(part.heights, part.anchors)):
            for name, (x, y, *_) in anchors.items():
                if name not in part.placeholders:
                    out.setdefault(name, (offset + index, x * _SCALE,
                                          (height - y) * _SCALE))
        offset += part.pages
    return sorted((name, *where) for name, where in out.items())


def join_parts(parts: list[PartLayout]) -> bytes:
    """One PDF of the parts in order: their pages, one outline, one set of named
    destinations (the placeholders left out), the document information of the first."""
    joined = _Joined()
    for part in parts:
        joined.add(part)
    return joined.pdf()


class _Joined:
    """:func:`join_parts` a part at a time: each part's pages are read in when it comes (the
    first half's while the second is still laid out), then :meth:`pdf` writes the whole."""

    def __init__(self):
        from pypdf import PdfWriter

        self._writer, self._parts, self._metadata = PdfWriter(), [], None

    def add(self, part: PartLayout) -> None:
        from pypdf import PdfReader

        reader = PdfReader(io.BytesIO(part.pdf))
        if not self._parts:
            self._metadata = reader.metadata
        self._writer.append(reader, import_outline=False)
        self._parts.append(part)

    def pdf(self) -> bytes:
        from pypdf.generic import (ArrayObject, DictionaryObject, FloatObject, NameObject,
                                   NumberObject, TextStringObject)

        writer, parts = self._writer, self._parts
        FOUND["subset_missing"] |= any(part.subset_missing for part in parts)
        writer.add_metadata(self._metadata or {})
        names = ArrayObject()
        for name, index, x, y in _destinations(parts):
            names += [TextStringObject(name), ArrayObject([
                writer.pages[index].indirect_reference, NameObject("/XYZ"), FloatObject(x),
                FloatObject(y), NumberObject(0)])]
        root = writer._root_object
        root[NameObject("/Names")] = DictionaryObject({NameObject("/Dests"): writer._add_object(
            DictionaryObject({NameObject("/Names"): names}))})
        _add_outline(writer, _outline(parts), None)
        out = io.BytesIO()
        writer.write(out)
        return out.getvalue()


def _add_outline(writer, tree, parent) -> None:
    from pypdf.generic import Fit

    for label, (page, x, y), children, state in tree:
        item = writer.add_outline_item(title=label, page_number=page, parent=parent,
                                       fit=Fit.xyz(left=x, top=y, zoom=0),
                                       is_open=state != "closed")
        _add_outline(writer, children, item)


def _receive(conn, process, kind: str):
    """The next message of ``kind`` on ``conn``; PartsFailed when the other side failed or
    is gone."""
    while not conn.poll(0.2):
        if process is not None and not process.is_alive() and not conn.poll(0):
            raise PartsFailed(f"the second half's process ended (exit {process.exitcode})")
    try:
        got, value = conn.recv()
    except (EOFError, OSError) as exc:
        raise PartsFailed(f"the other half's process is gone ({exc})") from None
    if got != kind:
        raise PartsFailed(str(value) if got == "failed" else f"expected {kind}, got {got}")
    return value


def _second_half(weasyprint, html: str | None, base_url: str | None, images: Callable,
                 conn) -> None:
    """The forked process: lay the second half out and send it (or why not) back.

    Started with its page (``html``): ``images()`` gives the plots' images (and, when it has
    an ``svgs()`` method, the plots' SVGs drawn meanwhile are sent with the half).  Started early
    (``html`` None): ``weasyprint()`` loads WeasyPrint, then the page comes through ``conn``
    as ``(html, base_url, specs)`` and ``images(specs)`` gives the images."""
    try:
        if html is None:
            weasyprint = weasyprint()
            html, base_url, specs = _receive(conn, None, "page")
            given = images(specs)
        else:
            given = images()

        def exchange(pages: int) -> tuple[int, int]:
            conn.send(("pages", pages))
            return tuple(_receive(conn, None, "pages"))

        part = layout_part(weasyprint, html, base_url, given, exchange)
        part.svgs = images.svgs() if hasattr(images, "svgs") else {}
        conn.send(("done", part))
    except BaseException as exc:  # noqa: BLE001 - whatever it is, the parent lays out alone
        try:
            conn.send(("failed", f"second half: {type(exc).__name__}: {exc}"))
        except (OSError, ValueError):
            pass
    finally:
        conn.close()


class SecondHalf:
    """The second half of the page laid out by a forked process, started at once.

    With its page (``html``): ``images()`` is called in that process for the plots'
    :class:`~.pdf.PlotImage`s (it draws or reads back their pixels there).  Without
    (``SecondHalf.early(load, images)``): the process loads WeasyPrint (``load()``) while
    this one reads the run, and waits for :meth:`start`.  Fork before any thread is started
    here."""

    def __init__(self, weasyprint, html: str | None, base_url: str | None, images: Callable):
        context = multiprocessing.get_context("fork")
        self._conn, there = context.Pipe()
        self._process = context.Process(target=_second_half, daemon=True,
                                        args=(weasyprint, html, base_url, images, there))
        self._process.start()
        there.close()

    @classmethod
    def early(cls, load: Callable, images: Callable) -> SecondHalf:
        """A process started before the page exists: ``load()`` returns the weasyprint
        module there, ``images(specs)`` the plots' images of the specs :meth:`start` sends."""
        return cls(load, None, None, images)

    def start(self, html: str, base_url: str, specs) -> None:
        """Send an early process its half of the page and what its images are made of."""
        try:
            self._conn.send(("page", (html, base_url, specs)))
        except (OSError, ValueError):
            pass   # the process is gone: its last message, if any, says why

    def exchange(self, pages: int) -> tuple[int, int]:
        """For the first half: its page count sent, return (0, pages in all)."""
        total = pages + self.pages()
        self.number(pages, total)
        return 0, total

    def pages(self) -> int:
        """The second half's page count (waits for its pages to be made)."""
        return _receive(self._conn, self._process, "pages")

    def number(self, before: int, total: int) -> None:
        """Tell the process the pages before its own and the pages in all."""
        try:
            self._conn.send(("pages", (before, total)))
        except (OSError, ValueError):
            pass   # the process is gone: its last message, if any, says why

    def result(self) -> PartLayout:
        """The second half laid out and written (waits for it)."""
        self.part = _receive(self._conn, self._process, "done")
        return self.part

    def svgs(self) -> dict:
        """The SVGs the process drew with its plots' pixels (empty before :meth:`result`)."""
        part = getattr(self, "part", None)
        return part.svgs if part is not None else {}

    def close(self) -> None:
        """Stop the process if it still runs (one waiting for a message is told to stop)."""
        if self._process.is_alive():
            try:
                self._conn.send(("stop", None))
            except (OSError, ValueError):
                pass
        self._conn.close()
        self._process.join(timeout=5)
        if self._process.is_alive():
            self._process.kill()
            self._process.join()


def render_in_children(halves: list[SecondHalf], pages: list[str], base_url: str,
                       specs: list, meanwhile: Callable[[], None]) -> bytes:
    """The joined PDF of ``pages`` laid out by the early processes ``halves`` (one each, in
    order, their images given by ``specs``), ``meanwhile()`` called while they lay out.

    Each half is sent by a thread of its own (a send waits until its process, still
    importing WeasyPrint, reads it) while ``meanwhile()`` runs here.

    Raises PartsFailed when a process fails (nothing is written)."""
    import threading

    senders = [threading.Thread(target=half.start, args=(page, base_url, given), daemon=True)
               for half, page, given in zip(halves, pages, specs)]
    for sender in senders:
        sender.start()
    try:
        meanwhile()
        joined = _Joined()   # pypdf imported while the halves are laid out
    finally:
        for sender in senders:
            sender.join()
    counts = [half.pages() for half in halves]
    for n, half in enumerate(halves):
        half.number(sum(counts[:n]), sum(counts))
    for half in halves:
        joined.add(half.result())
    return joined.pdf()
