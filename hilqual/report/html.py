"""``report.html``: one self-contained file (jinja2, autoescaped; plots inline as SVG).

Every plot is an ``<img>`` whose source is a base64 ``data:image/svg+xml`` URI: vector (sharp
on screen and in print), nothing fetched, and an SVG inside ``<img>`` cannot run script.
All text from results.json (titles, notes, reasons, metadata) goes through jinja2's
autoescaping (``select_autoescape``), so markup in it shows as text.  The same page, with its
print style sheet, is what :mod:`hilqual.report.pdf` lays out as report.pdf.
"""

from __future__ import annotations

import base64
import io
import os
from pathlib import Path

import re

import jinja2
import markupsafe
import matplotlib
from matplotlib.figure import Figure

from hilqual.fileio import write_atomic
from hilqual.report.plots import RC_PARAMS, Plot

__all__ = ["render_page", "page_html", "render_html", "plot_svg", "slim_svg", "plot_svgs", "svg_data_uri", "write_page",
           "write_text", "PLOT_WIDTH_IN"]

#: width of a plot on screen [in] (at 96 px/in about 830 px)
PLOT_WIDTH_IN = 8.6


#: names at least this long get line-break opportunities [characters]
BREAKABLE_CHARS = 16


def breakable(text) -> markupsafe.Markup:
    """``text`` escaped; a long metric or parameter name gets line-break opportunities after
    its ``_`` and ``.`` (``<wbr>``), so it wraps at its parts, never inside a word."""
    escaped = str(markupsafe.escape(text))
    if len(str(text)) < BREAKABLE_CHARS:
        return markupsafe.Markup(escaped)
    return markupsafe.Markup(escaped.replace("_", "_<wbr>").replace(".", ".<wbr>"))


def _anchor(exp_id) -> str:
    from hilqual.report.sections import anchor

    return anchor(str(exp_id))


_ENV = jinja2.Environment(
    loader=jinja2.FileSystemLoader(str(Path(__file__).with_name("templates"))),
    autoescape=jinja2.select_autoescape(enabled_extensions=("html", "j2", "xml"),
                                        default_for_string=True, default=True),
    undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
)
_ENV.filters["breakable"] = breakable
_ENV.filters["anchor"] = _anchor


_NAME_ONLY_GROUP = re.compile(r'^\s*<g id="[^"]*">\s*$')


def slim_svg(svg: bytes) -> bytes:
    """matplotlib's SVG without its ``<metadata>`` and the ``<g id=...>`` wrappers that only
    name an artist (about half the elements): the same drawing, which WeasyPrint lays out in
    about three quarters of the time.

    matplotlib writes one tag per line; the lines of a name-only group's start and end tags
    are dropped (a stack matches them).  Anything unexpected returns ``svg`` unchanged.
    """
    out, stack, in_metadata = [], [], False
    for line in svg.decode("utf-8").split("\n"):
        stripped = line.strip()
        if stripped == "<metadata>":
            in_metadata = True
        if in_metadata:
            in_metadata = stripped != "</metadata>"
            continue
        if stripped.startswith("<g") and not stripped.endswith("/>"):
            stack.append(bool(_NAME_ONLY_GROUP.match(line)))
            if stack[-1]:
                continue
        elif stripped == "</g>":
            if not stack:
                return svg
            if stack.pop():
                continue
        out.append(line)
    return svg if stack or in_metadata else "\n".join(out).encode("utf-8")


def plot_svg(plot: Plot) -> bytes:
    """Draw one plot on a figure of its own and return the (slimmed) SVG."""
    with matplotlib.rc_context(RC_PARAMS):
        fig = Figure(figsize=(PLOT_WIDTH_IN, plot.height_in))
        plot.draw(fig)
        buf = io.BytesIO()
        fig.savefig(buf, format="svg", metadata={"Date": None})
    return slim_svg(buf.getvalue())


_PENDING: list[Plot] = []  # the plots a forked worker draws (set before the fork)


def _draw_pending(indices: list[int]) -> list[bytes]:
    return [plot_svg(_PENDING[i]) for i in indices]


def plot_svgs(plots: list[Plot], *, parallel: bool = True) -> dict[str, bytes]:
    """The SVG of every plot, by key; with ``parallel``, every other plot in a forked process.

    The plots hold closures (not picklable), so the child inherits them by ``fork``; where
    that is not available, or on one core, everything is drawn here.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    forkable = "fork" in multiprocessing.get_all_start_methods()
    if not parallel or len(plots) < 4 or (os.cpu_count() or 1) < 2 or not forkable:
        return {p.key: plot_svg(p) for p in plots}
    _PENDING[:] = plots
    child = list(range(1, len(plots), 2))
    try:
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
            future = pool.submit(_draw_pending, child)
            mine = {i: plot_svg(plots[i]) for i in range(0, len(plots), 2)}
            theirs = dict(zip(child, future.result()))
    finally:
        _PENDING.clear()
    return {plots[i].key: (mine.get(i) if i in mine else theirs[i]) for i in range(len(plots))}


def svg_data_uri(svg: bytes) -> str:
    """An SVG as the ``data:`` URI of an ``<img>`` (no fetch, no script)."""
    return "data:image/svg+xml;base64," + base64.b64encode(svg).decode("ascii")


def write_text(path: Path, text: str) -> Path:
    """Write ``text`` through :func:`hilqual.fileio.write_atomic`: a unique temporary name
    beside ``path`` (never a fixed ``report.html.tmp`` a link could be placed at), fsynced,
    renamed into place, so a reader never sees half a file and a link at ``path`` is
    replaced, not followed."""
    return write_atomic(path, text)


def write_pages(page: str, folder: Path, stem: str, *, html: bool = True,
                pdf: bool = True) -> list[Path]:
    """``<stem>.html`` and/or ``<stem>.pdf`` of the rendered ``page`` in ``folder`` (made if
    missing), each written atomically; the paths written, HTML first."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    if html:
        written.append(write_text(folder / f"{stem}.html", page))
    if pdf:
        from hilqual.report.pdf import render_pdf

        written.append(render_pdf(page, folder / f"{stem}.pdf"))
    return written


def write_page(template: str, path: Path, **context) -> Path:
    """Render ``templates/<template>`` (autoescaped) into ``path`` atomically."""
    return write_text(path, _ENV.get_template(template).render(**context))


def page_html(content, sources: dict[str, str]) -> str:
    """The report page of ``content`` with ``sources`` (plot key -> ``<img>`` source)."""
    return _ENV.get_template("report.html.j2").render(c=content, images=sources)


def render_page(content, svgs: dict[str, bytes] | None = None) -> str:
    """The report page of ``content`` (a :class:`~hilqual.report.content.ReportContent`)."""
    svgs = dict(svgs or {})
    return page_html(content, {p.key: svg_data_uri(svgs[p.key] if p.key in svgs else plot_svg(p))
                               for p in content.all_plots()})


def render_html(content, path: Path, svgs: dict[str, bytes] | None = None) -> Path:
    """Write ``report.html`` for ``content``; ``svgs`` (plot key -> SVG) may be pre-rendered."""
    return write_text(path, render_page(content, svgs))
