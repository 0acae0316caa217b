"""The envelope map's page: ``envelope.html`` from ``summary.json`` (nothing recomputed).

Maps over (mean flow, natural frequency), drawn with the report's pieces
(:mod:`hilqual.report.plots`, :mod:`hilqual.report.html`), in the report's style:

- per rule, the better choice at each point (a rig's colour, "neither", "beyond the bench");
- per rig, its tracking NRMSE and its pressure NRMSE against an ideal actuator (log colour
  scale; x: H1 failed at a seed, NE: not emulated).
"""

from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path

import numpy as np

from matplotlib.ticker import NullFormatter

from hilqual.report.plots import PLAIN, Plot, margins

__all__ = ["render_envelope_html", "envelope_plots"]

CHOICE_COLORS = {"neither": "#e3e6ea", "beyond the bench": "#8d949b"}
RIG_COLORS = ("#1f5fa8", "#e67e22", "#2e8b57", "#7d3c98")


def _axes_grid(ax, summary) -> None:
    flows, freqs = summary["mean_flow_l_min"], summary["natural_frequency_hz"]
    ax.set_xticks(range(len(flows)), [f"{q:g}" for q in flows])
    ax.set_yticks(range(len(freqs)), [f"{f:g}" for f in freqs])
    ax.set_xlabel("mean flow into the rod side [l/min]")
    ax.set_ylabel("natural frequency [Hz]")
    ax.grid(False)


def _choice_plot(summary, rule: str, label: str) -> Plot:
    rigs = summary["rigs"]
    palette = {rig: RIG_COLORS[n % len(RIG_COLORS)] for n, rig in enumerate(rigs)} | CHOICE_COLORS
    grid = summary["better"][rule]

    def draw(fig):
        from matplotlib.colors import to_rgb
        from matplotlib.patches import Patch

        ax = fig.subplots(gridspec_kw=margins(fig, left_in=0.8, right_in=2.3, bottom_in=0.55))
        image = np.array([[to_rgb(palette[c]) for c in row] for row in grid])
        ax.imshow(image, origin="lower", aspect="auto", interpolation="nearest")
        _axes_grid(ax, summary)
        ax.legend(handles=[Patch(color=palette[k], label=k) for k in palette],
                  loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        ax.set_title(f"better choice: {label}")

    caption = (f"Better choice at each point, rule “{label}”: the rig that meets it (the lower "
               "tracking NRMSE where several do); “beyond the bench”: the environment's steady "
               f"load above {summary['load_pressure_limit_psi']:.0f} psi.")
    return Plot(f"envelope-choice-{rule}", "Better choice", caption, draw, 3.4)


def _value_plot(summary, rig: str, field: str, title: str) -> Plot:
    points = summary["points"]
    n_f, n_q = len(summary["natural_frequency_hz"]), len(summary["mean_flow_l_min"])
    values = np.full((n_f, n_q), np.nan)
    marks = {}
    for p in points:
        verdict = p["rigs"][rig]
        value = verdict.get(field)
        values[p["i_frequency"], p["i_flow"]] = np.nan if value is None else value
        if verdict["not_emulated"]:
            marks[(p["i_frequency"], p["i_flow"])] = "NE"
        elif verdict["health"] != "pass":
            marks[(p["i_frequency"], p["i_flow"])] = "x"
    limit = summary["nrmse_limit_pct"]

    def draw(fig):
        from matplotlib.colors import LogNorm
        from matplotlib.patches import Rectangle

        ax = fig.subplots(gridspec_kw=margins(fig, left_in=0.8, right_in=2.3, bottom_in=0.55))
        shown = np.clip(values, 0.3, 300.0)
        image = ax.imshow(shown, origin="lower", aspect="auto", interpolation="nearest",
                          cmap="RdYlGn_r", norm=LogNorm(0.5, 100.0))
        for (i, j), text in marks.items():
            ax.text(j, i, text, ha="center", va="center", fontsize=6.5, color="#111111")
        within = np.where(np.isfinite(values), values <= limit, False)
        for i, j in zip(*np.nonzero(within)):
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, lw=1.2, ec="#111111"))
        _axes_grid(ax, summary)
        bar = fig.colorbar(image, ax=ax, fraction=0.05, pad=0.02)
        bar.set_ticks([0.5, 1, 2, 5, 10, 20, 50, 100])
        bar.ax.yaxis.set_major_formatter(PLAIN)
        bar.ax.yaxis.set_minor_formatter(NullFormatter())
        bar.set_label("NRMSE [%] (≥ 100 shown as 100)")
        ax.set_title(f"{rig}: {title}")

    caption = (f"{title} of {rig} [%] (colour, log scale; grey where not measured). Framed: "
               f"within {limit:g} %. x: H1 failed at a seed; NE: not emulated (a supply valve "
               "starved).")
    return Plot(f"envelope-{rig}-{field}", title, caption, draw, 3.4)


def envelope_plots(summary: dict) -> list[Plot]:
    """Every plot of the page, in order."""
    plots = [_choice_plot(summary, rule, label) for rule, label in summary["rules"].items()]
    for rig in summary["rigs"]:
        plots.append(_value_plot(summary, rig, "tracking_nrmse_pct", "tracking NRMSE"))
        plots.append(_value_plot(summary, rig, "pressure_nrmse_pct",
                                 "pressure NRMSE against an ideal actuator"))
    return plots


def _rows(summary: dict) -> list[dict]:
    out = []
    for p in summary["points"]:
        cells = []
        for rig in summary["rigs"]:
            v = p["rigs"][rig]
            cells.append({"qualifies": v["qualifies"], "tracking": v["tracking_nrmse_pct"],
                          "pressure": v["pressure_nrmse_pct"], "health": v["health"],
                          "reasons": "; ".join(v["reasons"])})
        out.append({"f": p["natural_frequency_hz"], "q": p["mean_flow_l_min"],
                    "mass": p["mass_kg"], "load": p["load_pressure_psi"],
                    "better": p["better"], "cells": cells})
    return out


def render_envelope_html(folder: str | Path, summary: dict | None = None) -> Path:
    """Write ``envelope.html`` into ``folder`` from its ``summary.json`` (or ``summary``)."""
    from hilqual import __version__
    from hilqual.report.html import template
    from hilqual.report.html import plot_svgs, svg_data_uri, write_text

    folder = Path(folder)
    if summary is None:
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    plots = envelope_plots(summary)
    svgs = plot_svgs(plots, parallel=False)
    images = [(p, svg_data_uri(svgs[p.key])) for p in plots]
    page = template("envelope.html.j2").render(
        s=summary, images=images, rows=_rows(summary), version=__version__,
        generated_at=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"))
    return write_text(folder / "envelope.html", page)
