"""Plots of a sweep, saved as PNG and SVG in ``<out>/plots/`` for the report to include.

- ``metrics.{png,svg}``: a histogram per metric, the criteria bands on that metric shaded;
- ``pass_probability.{png,svg}``: probability of passing each criterion with its 95 %
  Clopper-Pearson interval;
- ``sensitivity.{png,svg}``: Spearman ρ of each parameter with each metric (a heat map,
  parameters in the order of their largest |ρ|).
"""

from __future__ import annotations

import math
import multiprocessing
import os
import sqlite3
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np

from hilqual import store
from hilqual.fileio import atomic_file
from hilqual.sweep.analysis import columns

__all__ = ["plot_summary", "import_matplotlib", "PLOT_NAMES"]

PLOT_NAMES = ("metrics", "pass_probability", "sensitivity")


class _Figures:
    """The two calls of pyplot the plots make, without pyplot (importing it, with its
    backends, was half of a sweep's plotting time): a figure on matplotlib's Agg canvas, as
    pyplot makes one with the Agg backend; nothing to close (no figure manager keeps it)."""

    @staticmethod
    def subplots(*args, figsize=None, **kwargs):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=figsize)
        FigureCanvasAgg(fig)
        return fig, fig.subplots(*args, **kwargs)

    @staticmethod
    def close(fig) -> None:
        return None

    @staticmethod
    def tight_layout(fig) -> None:
        """``fig.tight_layout()`` (its engine, as it makes it: ``rect=None``, one pass) without
        leaving a layout engine on the figure: with one (``tight_layout`` leaves a
        placeholder), every ``savefig`` lays the whole figure out once more before drawing it."""
        from matplotlib.layout_engine import TightLayoutEngine

        TightLayoutEngine(rect=None).execute(fig)


def _pyplot():
    import matplotlib.backends.backend_agg  # noqa: F401 - imported once, before a fork
    import matplotlib.backends.backend_svg  # noqa: F401 - what savefig imports for an SVG
    import matplotlib.figure  # noqa: F401
    import matplotlib.layout_engine  # noqa: F401
    from PIL import Image

    Image.preinit()  # the image plugins the first PNG saved imports

    return _Figures


def import_matplotlib() -> None:
    """Import the parts of matplotlib the plots use (ahead of :func:`plot_summary`)."""
    _pyplot()


def _save(fig, folder: Path, name: str) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "svg"):
        path = folder / f"{name}.{ext}"
        with atomic_file(path, "wb") as handle:  # never through a link placed at path
            fig.savefig(handle, dpi=110, format=ext)
        paths.append(path)
    return paths


def _band_interval(expected: dict) -> tuple[float, float] | None:
    if "between" in expected:
        return tuple(expected["between"])
    if "at_least" in expected:
        return (expected["at_least"], math.inf)
    if "at_most" in expected:
        return (-math.inf, expected["at_most"])
    return None


def _metrics_figure(plt, summary: dict, data: dict):
    names = [n for n in summary["metrics"] if summary["metrics"][n]["n"] > 0]
    cols = min(3, max(1, len(names)))
    rows = max(1, math.ceil(len(names) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    for ax in axes.flat[len(names):]:
        ax.set_visible(False)
    for ax, name in zip(axes.flat, names):
        values = data["metrics"][name]
        finite = values[np.isfinite(values)]
        ax.hist(finite, bins=min(40, max(5, int(math.sqrt(finite.size)))), color="#4c72b0")
        for criterion in summary["criteria"]:
            interval = _band_interval(criterion["expected"]) if criterion["metric"] == name else None
            if interval:
                low = interval[0] if math.isfinite(interval[0]) else min(finite.min(), interval[1])
                high = interval[1] if math.isfinite(interval[1]) else max(finite.max(), interval[0])
                ax.axvspan(low, high, color="#55a868", alpha=0.15)
        unit = summary["metrics"][name]["unit"]
        missing = summary["metrics"][name]["missing"]
        ax.set_xlabel(f"{name} [{unit}]" if unit else name, fontsize=8)
        ax.set_ylabel("samples", fontsize=8)
        ax.set_title(f"n = {finite.size}" + (f", {missing} not measured" if missing else ""),
                     fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle(f"{summary['experiment']}: metric distributions", fontsize=9)
    plt.tight_layout(fig)
    return fig


def _probability_figure(plt, summary: dict):
    criteria = summary["criteria"]
    fig, ax = plt.subplots(figsize=(6.5, 0.45 * max(2, len(criteria)) + 1.0))
    y = np.arange(len(criteria))
    p = np.array([c["probability"] if c["probability"] is not None else np.nan for c in criteria])
    low = np.array([c["ci"][0] if c["ci"][0] is not None else np.nan for c in criteria])
    high = np.array([c["ci"][1] if c["ci"][1] is not None else np.nan for c in criteria])
    colors = ["#c44e52" if c["kind"] == "requirement" else "#4c72b0" for c in criteria]
    ax.barh(y, p, color=colors, alpha=0.8)
    ax.errorbar(p, y, xerr=[p - low, high - p], fmt="none", ecolor="black", capsize=3)
    for k, c in enumerate(criteria):
        if c["probability"] is not None:
            label = f"{c['probability']:.3f} [{c['ci'][0]:.3f}, {c['ci'][1]:.3f}]"
            inside = c["probability"] > 0.6
            ax.text(c["probability"] - 0.02 if inside else c["ci"][1] + 0.02, k, label,
                    va="center", ha="right" if inside else "left", fontsize=7)
    ax.set_yticks(y, [f"{c['name']} ({c['kind']})" for c in criteria], fontsize=7)
    ax.set_xlim(0, 1)
    ax.set_xlabel("probability of passing (95 % Clopper-Pearson interval)", fontsize=8)
    ax.set_title(f"{summary['experiment']}: {summary['samples']['done']} samples", fontsize=9)
    plt.tight_layout(fig)
    return fig


def _sensitivity_figure(plt, summary: dict):
    metrics = [m for m, ranking in summary["sensitivity"].items()
               if any(r["spearman_rho"] is not None for r in ranking)]
    if not metrics:
        return None
    parameters = list(summary["parameters"])
    rho = np.full((len(parameters), len(metrics)), np.nan)
    for j, metric in enumerate(metrics):
        for entry in summary["sensitivity"][metric]:
            if entry["spearman_rho"] is not None:
                rho[parameters.index(entry["parameter"]), j] = entry["spearman_rho"]
    order = np.argsort(-np.nanmax(np.abs(np.nan_to_num(rho)), axis=1), kind="stable")
    rho, parameters = rho[order], [parameters[i] for i in order]
    fig, ax = plt.subplots(figsize=(1.1 * len(metrics) + 3.5, 0.45 * len(parameters) + 1.8))
    image = ax.imshow(rho, cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
    for (i, j), value in np.ndenumerate(rho):
        if np.isfinite(value):
            ax.text(j, i, f"{value:+.2f}", ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(metrics)), metrics, rotation=35, ha="right", fontsize=7)
    ax.set_yticks(range(len(parameters)), parameters, fontsize=7)
    fig.colorbar(image, ax=ax, label="Spearman ρ")
    ax.set_title(f"{summary['experiment']}: sensitivity (rank correlation)", fontsize=9)
    plt.tight_layout(fig)
    return fig


def _figure(plt, name: str, summary: dict, data: dict):
    """The figure ``name`` of :data:`PLOT_NAMES` (None when it has nothing to show)."""
    if name == "metrics":
        return _metrics_figure(plt, summary, data)
    if name == "pass_probability":
        return _probability_figure(plt, summary) if summary["criteria"] else None
    return _sensitivity_figure(plt, summary)


def _draw(name: str, summary: dict, data: dict, folder: Path) -> list[Path]:
    """Draw and save one plot; the files written."""
    plt = _pyplot()
    fig = _figure(plt, name, summary, data)
    if fig is None:
        return []
    try:
        return _save(fig, folder, name)
    finally:
        plt.close(fig)


_FORKED: dict = {}   # what a forked worker draws (set before the fork)


def _draw_forked(name: str) -> list[Path]:
    return _draw(name, _FORKED["summary"], _FORKED["data"], _FORKED["folder"])


def plot_summary(out: Path, summary: dict, *, parallel: bool = True,
                 data: dict | None = None) -> list[Path]:
    """Draw the three plots of a sweep from its database and summary; return the files.

    ``data`` is the summary's :func:`~hilqual.sweep.analysis.columns` when the caller has
    them (:func:`~hilqual.sweep.analysis.summary_and_columns`); otherwise they are read from
    the database.  The metric histograms (about 60 % of the drawing time) are drawn in a
    forked process while this one draws the other two, where ``fork`` exists, there is more
    than one core and ``parallel``; the files are the same either way.
    """
    if data is None:
        connection = sqlite3.connect(Path(out) / store.DB_NAME)
        try:
            data = columns(connection, list(summary["parameters"]))
        finally:
            connection.close()
    folder = Path(out) / "plots"
    forkable = "fork" in multiprocessing.get_all_start_methods()
    if not (parallel and forkable and (os.cpu_count() or 1) > 1):
        return [path for name in PLOT_NAMES for path in _draw(name, summary, data, folder)]
    _pyplot()  # imported once, before the fork
    _FORKED.update(summary=summary, data=data, folder=folder)
    try:
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
            first = pool.submit(_draw_forked, PLOT_NAMES[0])
            rest = [path for name in PLOT_NAMES[1:] for path in _draw(name, summary, data, folder)]
            try:
                return first.result() + rest
            except BrokenProcessPool:  # the worker died (killed, out of memory): drawn here
                return _draw(PLOT_NAMES[0], summary, data, folder) + rest
    finally:
        _FORKED.clear()
