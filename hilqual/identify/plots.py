"""Plots of an identification, as SVG bytes for the page (matplotlib's object API, no pyplot).

- ``convergence``: every evaluation's objective in the order asked, and the best so far
  (log scale: the objective spans band widths to penalties);
- ``identifiability``: the standard error of each parameter in its declared range (the
  ``determined`` threshold drawn) and the correlation matrix at the optimum.
"""

from __future__ import annotations

import io

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from hilqual.report.plots import RC_PARAMS

__all__ = ["convergence_svg", "identifiability_svg"]

_WIDTH_IN = 8.6


def _svg(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="svg", metadata={"Date": None})
    return buf.getvalue()


def convergence_svg(rows: list[dict]) -> bytes:
    """Objective [band widths] of each evaluation and the best so far."""
    with matplotlib.rc_context(RC_PARAMS):
        fig = Figure(figsize=(_WIDTH_IN, 2.8))
        ax = fig.add_subplot()
        n = [r["n"] for r in rows]
        floor = 1e-3  # zero (every band met) drawn at the bottom of the log axis
        ax.plot(n, [max(r["objective"], floor) for r in rows], ".", ms=3, color="#1f5fa8",
                label="evaluation")
        ax.step(n, [max(r["best"], floor) for r in rows], where="post", color="#c0392b",
                label="best so far")
        ax.set_yscale("log")
        ax.set_xlabel("evaluation")
        ax.set_ylabel("objective [band widths]")
        ax.legend(loc="upper right")
        fig.tight_layout()
        return _svg(fig)


def identifiability_svg(names: list[str], sigma: list[float], threshold: float,
                        correlation: list[list[float | None]]) -> bytes:
    """Standard errors (unit cube of the declared scale) and correlations at the optimum."""
    with matplotlib.rc_context(RC_PARAMS):
        fig = Figure(figsize=(_WIDTH_IN, 0.5 + 0.35 * max(len(names), 4)))
        left, right = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.2, 1.0]})
        y = np.arange(len(names))
        shown = np.minimum(np.asarray(sigma, dtype=float), 10.0)
        colours = ["#2e8b57" if s <= threshold else "#b02a37" for s in sigma]
        left.barh(y, shown, color=colours)
        left.axvline(threshold, color="#444444", lw=0.8, ls="--")
        left.set_xscale("log")
        left.set_yticks(y, [n.split(".", 1)[1] for n in names])
        left.invert_yaxis()
        left.set_xlabel("standard error [share of the range]; dashed: determined below")
        matrix = np.array([[np.nan if v is None else v for v in row] for row in correlation])
        image = right.imshow(matrix, vmin=-1, vmax=1, cmap="RdBu_r")
        right.set_xticks(y, [str(i + 1) for i in y])
        right.set_yticks(y, [str(i + 1) for i in y])
        right.grid(False)
        right.set_title("correlation (rows/columns in the order at left)")
        fig.colorbar(image, ax=right, shrink=0.8)
        fig.tight_layout()
        return _svg(fig)
