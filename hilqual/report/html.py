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
import re
from pathlib import Path

import jinja2
import markupsafe

from hilqual._jit_cache import cache_root
from hilqual.fileio import write_atomic
from hilqual.report.figures import PLOT_WIDTH_IN, FigureJobs, build_figure, figure_svg, slim_svg
from hilqual.report.plots import Plot

__all__ = ["ENVIRONMENT", "template", "render_page", "page_html", "render_html", "plot_svg", "slim_svg", "plot_svgs", "svg_data_uri", "write_page",
           "write_text", "PLOT_WIDTH_IN"]

#: names at least this long get line-break opportunities [characters]
BREAKABLE_CHARS = 16


def breakable(text) -> markupsafe.Markup:
    """``text`` escaped; a long metric or parameter name -- alone or in a band such as
    ``> 1 × C1:torque_noise_share_pct`` -- gets line-break opportunities after its ``_``,
    ``:`` and a ``.`` between letters (``<wbr>``), so it wraps at its parts, never inside a
    word or a number."""
    escaped = str(markupsafe.escape(text))
    if len(str(text)) < BREAKABLE_CHARS:
        return markupsafe.Markup(escaped)
    return markupsafe.Markup(_NAME_PARTS.sub(r"\g<0><wbr>", escaped))


#: where a name may break: after ``_`` or ``:``, or a ``.`` between letters
_NAME_PARTS = re.compile(r"[_:]|(?<=[A-Za-z])\.(?=[A-Za-z])")


def _anchor(exp_id) -> str:
    from hilqual.report.sections import anchor

    return anchor(str(exp_id))


class _CompiledTemplates(jinja2.BytecodeCache):
    """The templates compiled to Python code, kept in ``<cache>/report-templates`` (jinja2
    checks each against its template's source and compiles again when it changed; the report
    page's took a fifth of a second to compile).  A folder that cannot be read or written
    only means compiling every time."""

    @staticmethod
    def _path(bucket) -> Path:
        return cache_root() / "report-templates" / f"{bucket.key}.code"

    def load_bytecode(self, bucket) -> None:
        try:
            with open(self._path(bucket), "rb") as handle:
                bucket.load_bytecode(handle)
        except (OSError, ValueError, EOFError, TypeError):   # missing, unreadable, torn
            bucket.reset()

    def dump_bytecode(self, bucket) -> None:
        buffer = io.BytesIO()
        bucket.write_bytecode(buffer)
        try:
            self._path(bucket).parent.mkdir(parents=True, exist_ok=True)
            write_atomic(self._path(bucket), buffer.getvalue())
        except OSError:
            pass


#: the one jinja2 environment of every HTML page hilqual writes (run, compare, sweep,
#: envelope, identify): the templates of ``hilqual/report/templates``, autoescaped, strict
ENVIRONMENT = jinja2.Environment(
    loader=jinja2.FileSystemLoader(str(Path(__file__).with_name("templates"))),
    autoescape=jinja2.select_autoescape(enabled_extensions=("html", "j2", "xml"),
                                        default_for_string=True, default=True),
    undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
    bytecode_cache=_CompiledTemplates(),
)
ENVIRONMENT.filters["breakable"] = breakable
ENVIRONMENT.filters["anchor"] = _anchor


def template(name: str) -> jinja2.Template:
    """A page template of :data:`ENVIRONMENT` (``"compare.html.j2"``, ...)."""
    return ENVIRONMENT.get_template(name)


def plot_svg(plot: Plot) -> bytes:
    """Draw one plot on a figure of its own and return the (slimmed) SVG."""
    return figure_svg(build_figure(plot))


def plot_svgs(plots: list[Plot], *, parallel: bool = True) -> dict[str, bytes]:
    """The SVG of every plot, by key; with ``parallel``, shared with a forked process
    (:class:`hilqual.report.figures.FigureJobs`)."""
    with FigureJobs(plots, pixels=False, parallel=parallel) as jobs:
        return jobs.svgs()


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


def write_page(name: str, path: Path, **context) -> Path:
    """Render the template ``name`` (autoescaped) into ``path`` atomically."""
    return write_text(path, template(name).render(**context))


def page_html(content, sources: dict[str, str]) -> str:
    """The report page of ``content`` with ``sources`` (plot key -> ``<img>`` source)."""
    return template("report.html.j2").render(c=content, images=sources)


def render_page(content, svgs: dict[str, bytes] | None = None) -> str:
    """The report page of ``content`` (a :class:`~hilqual.report.content.ReportContent`)."""
    svgs = dict(svgs or {})
    return page_html(content, {p.key: svg_data_uri(svgs[p.key] if p.key in svgs else plot_svg(p))
                               for p in content.all_plots()})


def render_html(content, path: Path, svgs: dict[str, bytes] | None = None) -> Path:
    """Write ``report.html`` for ``content``; ``svgs`` (plot key -> SVG) may be pre-rendered."""
    return write_text(path, render_page(content, svgs))
