"""``report.html``: one self-contained file (jinja2, autoescaped; plots inline as SVG).

Every plot is an ``<img>`` whose source is a base64 ``data:image/svg+xml`` URI: vector (sharp
on screen and in print), nothing fetched, and an SVG inside ``<img>`` cannot run script.
All text from results.json (titles, notes, reasons, metadata) goes through jinja2's
autoescaping (``select_autoescape``), so markup in it shows as text.
"""

from __future__ import annotations

import base64
import io
from pathlib import Path

import jinja2
import matplotlib
from matplotlib.figure import Figure

from hilqual.report.content import ReportContent
from hilqual.report.plots import RC_PARAMS, Plot

__all__ = ["render_html", "plot_svg", "svg_data_uri", "write_page", "PLOT_WIDTH_IN"]

#: width of a plot on screen [in] (at 96 px/in about 830 px)
PLOT_WIDTH_IN = 8.6

_ENV = jinja2.Environment(
    loader=jinja2.FileSystemLoader(str(Path(__file__).with_name("templates"))),
    autoescape=jinja2.select_autoescape(enabled_extensions=("html", "j2", "xml"),
                                        default_for_string=True, default=True),
    undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
)


def plot_svg(plot: Plot) -> bytes:
    """Draw one plot on a figure of its own and return the SVG."""
    with matplotlib.rc_context(RC_PARAMS):
        fig = Figure(figsize=(PLOT_WIDTH_IN, plot.height_in))
        plot.draw(fig)
        buf = io.BytesIO()
        fig.savefig(buf, format="svg", metadata={"Date": None})
    return buf.getvalue()


def svg_data_uri(svg: bytes) -> str:
    """An SVG as the ``data:`` URI of an ``<img>`` (no fetch, no script)."""
    return "data:image/svg+xml;base64," + base64.b64encode(svg).decode("ascii")


def write_page(template: str, path: Path, **context) -> Path:
    """Render ``templates/<template>`` (autoescaped) into ``path``: written beside it, then
    renamed into place, so a reader never sees half a page."""
    html = _ENV.get_template(template).render(**context)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(html, encoding="utf-8")
    tmp.replace(path)
    return path


def render_html(content: ReportContent, path: Path, svgs: dict[str, bytes] | None = None) -> Path:
    """Write ``report.html`` for ``content``; ``svgs`` (plot key -> SVG) may be pre-rendered."""
    svgs = dict(svgs or {})
    images = {}
    for plot in content.all_plots():
        svg = svgs.get(plot.key)
        if svg is None:
            svg = plot_svg(plot)
        images[plot.key] = svg_data_uri(svg)
    return write_page("report.html.j2", path, c=content, images=images)
