"""The report's plots across a run: a metric over the points of a sweep, every point's trace
overlaid, a reference trace against the emulation, and the trends over the history's runs.

Same conventions as :mod:`hilqual.report.plots` (display units, legends outside the axes,
nothing computed: values, shifts and bands are read from results.json and the history).
"""

from __future__ import annotations

import math

from typing import TYPE_CHECKING

import numpy as np

from hilqual.columns import TIME_COLUMN
from hilqual.report.lazytrace import frame_of
from hilqual.report.plots import (COLORS, Plot, axis_label, display_signal, envelope,
                                  legend_outside, margins, plain_formatter, signal_label)

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["sweep_plot", "sweep_trace_plot", "reference_plot", "trend_plots"]


def _band_interval(band: dict) -> tuple[float, float] | None:
    if "between" in band:
        return tuple(band["between"])
    if "approx" in band:
        half = band.get("absolute", abs(band["approx"]) * band.get("tolerance", 0.0))
        return (band["approx"] - half, band["approx"] + half)
    return None


def sweep_plot(base_id: str, key: str, points: list[tuple[float, str, float]], metric: str,
               unit: str, real: dict | None = None) -> Plot:
    """A metric against the swept value; ``points`` = ``(x, x as written, metric value)``.

    ``real``: ``{"x", "y", "band", "label"}`` draws the real-backhoe value the thesis gives
    at ``x`` (B6: 4.7 Hz at J = 250 kg·m²) with its band as an error bar.
    """
    pts = sorted(points)

    def draw(fig):
        ax = fig.subplots(gridspec_kw=margins(fig))
        xs, ys = [p[0] for p in pts], [p[2] for p in pts]
        ax.plot(xs, ys, "o-", color=COLORS["a"], label=f"emulation {metric}")
        for x, _, y in pts:
            if np.isfinite(y):
                ax.annotate(f"{y:.3g}", (x, y), xytext=(4, 4), textcoords="offset points",
                            fontsize=7)
        if real:
            interval = _band_interval(real.get("band") or {})
            yerr = None if interval is None else [[real["y"] - interval[0]],
                                                  [interval[1] - real["y"]]]
            ax.errorbar([real["x"]], [real["y"]], yerr=yerr, fmt="*", ms=11,
                        color=COLORS["b"], capsize=3, label=real["label"])
        positive = [x for x in xs if x and x > 0]
        if positive and max(positive) / min(positive) >= 5:
            ax.set_xscale("log")
            import matplotlib.ticker

            ax.xaxis.set_major_formatter(plain_formatter())
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            ax.set_xticks(sorted(set(positive)))
        ax.set_xlabel(key)
        ax.set_ylabel(f"{metric} [{unit}]" if unit else metric)
        legend_outside(ax)
        ax.set_title(f"{base_id}: {metric} across the sweep of {key}")

    caption = f"{metric} at each point of the sweep of {key}."
    if real:
        caption += f" Star: {real['label']}, the bar its band (reference_features)."
    return Plot(f"{base_id}-sweep-{metric}", f"Sweep: {metric}", caption, draw, 2.8)


def sweep_trace_plot(base_id: str, key: str, traces: list[tuple[str, object]],
                     column: str) -> Plot:
    """One column of every sweep point's trace (a frame or a lazily read
    :class:`~hilqual.report.lazytrace.Trace`) on one axes (Fig. 62: pressure after a stop)."""

    def draw(fig):
        ax = fig.subplots(gridspec_kw=margins(fig))
        import matplotlib

        cmap = matplotlib.colormaps["viridis"]
        for n, (label, trace) in enumerate(traces):
            frame = frame_of(trace)
            t = frame["time_s"].to_numpy(float)
            ax.plot(*envelope(t, display_signal(column, frame[column].to_numpy(float))),
                    color=cmap(n / max(len(traces) - 1, 1)), lw=0.8, label=f"{key} = {label}")
        ax.set_ylabel(axis_label(column))
        ax.set_xlabel("time [s]")
        legend_outside(ax)
        ax.set_title(f"{base_id}: {signal_label(column)} at every sweep point")

    return Plot(f"{base_id}-sweep-trace", f"Sweep traces: {column}",
                f"{column} of every sweep point.", draw, 2.8)


def reference_plot(name: str, exp_id: str, lines: list[dict]) -> Plot:
    """Reference columns against the emulation shifted by the recorded alignment.

    ``lines``: ``{"reference_column", "emulation_column", "reference", "emulation",
    "shift_s", "nrmse", "correlation"}``: the reference CSV and the run's trace (frames or
    lazily read :class:`~hilqual.report.lazytrace.Trace`s, SI columns), the emulation drawn
    shifted by ``shift_s`` [s].
    """

    def draw(fig):
        rows = max(len(lines), 1)
        axes = fig.subplots(rows, 1, sharex=True, squeeze=False,
                            gridspec_kw=margins(fig, rows=rows))[:, 0]
        for ax, c in zip(axes, lines):
            ref, emu = frame_of(c["reference"]), frame_of(c["emulation"])
            t_ref, t_emu = (ref[TIME_COLUMN].to_numpy(float),
                            emu[TIME_COLUMN].to_numpy(float) - c["shift_s"])
            y_ref = ref[c["reference_column"]].to_numpy(float)
            y_emu = emu[c["emulation_column"]].to_numpy(float)
            ax.plot(*envelope(t_ref, display_signal(c["reference_column"], y_ref)),
                    color=COLORS["ref_trace"], lw=1.0,
                    label=f"reference {c['reference_column']}")
            ax.plot(*envelope(t_emu, display_signal(c["emulation_column"], y_emu)),
                    color=COLORS["emu"], label=f"emulation {c['emulation_column']}\n"
                                               f"(shifted {c['shift_s']:+.3f} s)")
            ax.set_ylabel(axis_label(c["reference_column"]))
            legend_outside(ax)
            ax.set_title(f"{name} vs {exp_id}: {c['reference_column']}, NRMSE "
                         f"{c['nrmse']:.3g}, r = {c['correlation']:.3g}")
        axes[-1].set_xlabel("time [s] (reference time base)")

    return Plot(f"{exp_id}-vs-{name}", f"Against {name}",
                "The emulated trace shifted by the alignment the run recorded "
                "(reference_comparisons of results.json).", draw, 1.0 + 1.9 * max(len(lines), 1))


def _trend_axes(ax, history, exp_id, metric, unit, rank, n_runs, current_run) -> None:
    sel = history[(history["experiment"] == exp_id) & (history["metric"] == metric)]
    points = sorted(sel["point"].unique())
    for k, point in enumerate(points):
        one = sel[sel["point"] == point]
        x, y = one["run"].map(rank).to_numpy(float), one["value"].to_numpy(float)
        order = np.argsort(x)
        ax.plot(x[order], y[order], "o-", ms=3, lw=0.8, alpha=1.0 if k == 0 else 0.6,
                label=f"point {point}" if len(points) > 1 else None)
        current = (one["run"] == current_run).to_numpy()
        if current.any():
            ax.plot(x[current], y[current], "o", ms=5, color=COLORS["b"])
    if len(points) > 1:
        ax.legend(fontsize=5.5, frameon=False)
    import matplotlib.ticker

    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.set_xlim(-0.5, n_runs - 0.5)
    ax.set_title(f"{exp_id}\n{metric} [{unit}]", fontsize=7)
    ax.set_xlabel("run #", fontsize=6.5)


def trend_plots(history: pd.DataFrame, series: list[tuple[str, str, str]],
                current_run: str) -> list[Plot]:
    """Small multiples of ``(experiment, metric, unit)`` over the runs of the history."""
    if history.empty or not series:
        return []
    order = (history.drop_duplicates("run").sort_values("started_at", kind="stable")["run"]
             .tolist())
    rank = {run: n for n, run in enumerate(order)}
    plots = []
    for start in range(0, len(series), 6):
        chunk = series[start:start + 6]
        rows = int(math.ceil(len(chunk) / 3))

        def draw(fig, chunk=chunk, rows=rows):
            axes = np.atleast_1d(fig.subplots(rows, 3, squeeze=False, gridspec_kw=margins(
                fig, rows=rows, top_in=0.4, hspace_in=0.75, wspace=0.35, right_in=0.2)).ravel())
            for ax, (exp_id, metric, unit) in zip(axes, chunk):
                _trend_axes(ax, history, exp_id, metric, unit, rank, len(order), current_run)
            for ax in axes[len(chunk):]:
                ax.axis("off")

        plots.append(Plot(f"trend-{start}", "Trends over the runs",
                          "Each point is a run in history.sqlite, oldest first; red: this run.",
                          draw, 1.9 * rows + 0.3))
    return plots
