"""The report's trace baselines: each compared signal against its approved trace, in its tube.

Read from results.json (each experiment's ``trace_comparisons``, the gate's
``trace_baseline``), the run's traces and the reference traces the entries name; the tube is
drawn with :func:`hilqual.metrics.tube.tube_bounds` and the tolerances the run recorded, so the
picture is the comparison the gate made.  A table lists every signal; a plot per trace shows
each signal that differs from its reference at all -- the approved trace, the run, the tube --
with the first exit marked and a close-up around it.  A signal identical to its reference
(bit for bit, as stored) is a row of the table: drawn, it would be one line on another.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hilqual.errors import HilqualError
from hilqual.report.plots import (COLORS, HEALTH_COLOR, Plot, axis_label, display_signal,
                                  envelope, legend_outside, margins, signal_label)
from hilqual.report.run import RunData, TIME_COLUMN, finite, read_trace_columns
from hilqual.report.verdicts import DASH

__all__ = ["tube_part", "tube_plot", "MAX_TUBE_PLOTS"]

#: most traces drawn (those that left their tubes first)
MAX_TUBE_PLOTS = 12
_ZOOM_TOLERANCES = 25      # the close-up spans this many time tolerances each side of the exit


def _trace_paths(run: RunData, exp: dict) -> dict[str, Path]:
    names = exp.get("traces") or [exp.get("trace")]
    return {Path(n).stem: run.run_dir / n for n in names if n}


def _row(exp: dict, e: dict) -> dict:
    exit_s = e.get("first_exit_s")
    return {"experiment": exp["id"], "trace": e.get("trace", DASH), "signal": e.get("signal"),
            "status": e.get("status", DASH), "reason": e.get("reason") or "",
            "nrmse": f"{e['nrmse_pct']:.3g} %" if finite(e.get("nrmse_pct")) else DASH,
            "exit": f"{exit_s:.3f} s" if finite(exit_s) else DASH}


def tube_part(run: RunData) -> dict:
    """``{"recorded", "message", "rows", "plots", "left", "compared"}`` of the run."""
    summary = (run.results.get("gate") or {}).get("trace_baseline")
    if not isinstance(summary, dict):
        return {"recorded": False, "rows": [], "plots": [], "left": 0, "compared": 0,
                "message": "Trace baselines not recorded by this run."}
    rows, drawn = [], []
    for exp in run.experiments:
        paths = _trace_paths(run, exp)
        by_trace: dict[str, list[dict]] = {}
        for e in exp.get("trace_comparisons") or []:
            rows.append(_row(exp, e))
            by_trace.setdefault(e.get("trace"), []).append(e)
        for trace, entries in by_trace.items():
            moved = [e for e in entries if e.get("status") in ("pass", "fail")
                     and not e.get("identical")]
            if moved and trace in paths:
                drawn.append((any(e["status"] == "fail" for e in moved), exp["id"], trace,
                              paths[trace], moved))
    drawn.sort(key=lambda d: not d[0])
    plots = [tube_plot(exp_id, trace, path, moved) for _, exp_id, trace, path, moved
             in drawn[:MAX_TUBE_PLOTS]]
    return {"recorded": True, "rows": rows, "plots": plots, "message": _message(summary, drawn),
            "left": int(summary.get("left_tube") or 0), "compared": int(summary.get("compared")
                                                                        or 0)}


def _message(summary: dict, drawn: list) -> str:
    if not summary.get("folder"):
        return "The traces were not compared with an approved run (--no-trace-baseline)."
    text = (f"{summary.get('compared', 0)} signals compared with the approved traces in "
            f"{summary['folder']}: {summary.get('left_tube', 0)} left their tubes, "
            f"{summary.get('not_compared', 0)} not compared.")
    if not drawn:
        return text + " Every compared signal is identical to its approved trace."
    shown = min(len(drawn), MAX_TUBE_PLOTS)
    return text + (f" {len(drawn)} trace(s) differ from their references; {shown} drawn (those "
                   "that left their tubes first).")


def _load(run_path: Path, moved: list[dict]):
    """(run frame, {signal: reference frame}, problems)."""
    signals = [e["signal"] for e in moved]
    problems, references = [], {}
    try:
        frame = read_trace_columns(run_path, signals)
    except HilqualError as exc:
        return None, {}, [str(exc)]
    for e in moved:
        try:
            references[e["signal"]] = read_trace_columns(Path(e["reference"]), [e["signal"]])
        except HilqualError as exc:
            problems.append(f"{e['signal']}: {exc}")
    return frame, references, problems


def _draw_signal(ax, zoom, frame, reference, e: dict) -> None:
    from hilqual.metrics.tube import tube_bounds

    signal = e["signal"]
    t_ref = reference[TIME_COLUMN].to_numpy(float)
    y_ref = reference[signal].to_numpy(float)
    t = frame[TIME_COLUMN].to_numpy(float)
    y = frame[signal].to_numpy(float)
    lower, upper = tube_bounds(t_ref, y_ref, t, time_tolerance=e["time_tolerance_s"],
                               value_tolerance=e["value_tolerance"])
    exit_s = e.get("first_exit_s")
    for axes, keep in ((ax, slice(None)), (zoom, _window(t, exit_s, e["time_tolerance_s"]))):
        if axes is None:
            continue
        tt = t[keep]
        lo_t, lo = envelope(tt, display_signal(signal, lower[keep]))
        hi_t, hi = envelope(tt, display_signal(signal, upper[keep]))
        axes.fill_between(hi_t, np.interp(hi_t, lo_t, lo), hi, color=COLORS["band"], alpha=0.22,
                          lw=0, label="tube")
        inside = (t_ref >= tt[0]) & (t_ref <= tt[-1])
        axes.plot(*envelope(t_ref[inside], display_signal(signal, y_ref[inside])),
                  color=COLORS["ref_trace"], lw=0.8, label="approved")
        axes.plot(*envelope(tt, display_signal(signal, y[keep])), color=COLORS["a"], lw=0.8,
                  label="this run")
        if finite(exit_s):
            value = display_signal(signal, np.array([e["first_exit_value"]]))
            axes.axvline(exit_s, color=HEALTH_COLOR, lw=0.8, ls="--")
            axes.plot([exit_s], value, "o", color=HEALTH_COLOR, ms=4,
                      label=f"first exit {exit_s:.3f} s")
        axes.set_ylabel(axis_label(signal))
    ax.set_title(f"{signal_label(signal)}: {e['status']}", loc="left")
    legend_outside(zoom if zoom is not None else ax)


def _window(t: np.ndarray, exit_s, tolerance: float) -> slice:
    if not finite(exit_s):
        return slice(0, 0)
    half = _ZOOM_TOLERANCES * max(tolerance, 1e-3)
    lo, hi = np.searchsorted(t, [exit_s - half, exit_s + half])
    return slice(int(lo), int(max(hi, lo + 2)))


def tube_plot(exp_id: str, trace: str, run_path: Path, moved: list[dict]) -> Plot:
    """The signals of one trace that differ from their references, each with its tube; a
    close-up at the first exit beside each signal that left its tube."""
    rows = len(moved)
    # read here, not in draw: the plot cache keys a plot by the data its closure holds
    frame, references, problems = _load(run_path, moved)

    def draw(fig):
        grid = fig.add_gridspec(rows, 2, width_ratios=(2.2, 1), **margins(fig, rows=rows))
        for n, e in enumerate(moved):
            ax = fig.add_subplot(grid[n, 0])
            left = finite(e.get("first_exit_s"))
            zoom = fig.add_subplot(grid[n, 1]) if left else None
            if frame is None or e["signal"] not in references:
                ax.text(0.5, 0.5, "; ".join(problems) or "not readable", ha="center",
                        va="center", transform=ax.transAxes, fontsize=7, wrap=True)
                continue
            _draw_signal(ax, zoom, frame, references[e["signal"]], e)
            if zoom is not None:
                zoom.set_title("at the first exit", loc="left")
        fig.axes[-1].set_xlabel("time [s]")

    left = [e["signal"] for e in moved if e["status"] == "fail"]
    caption = (f"{exp_id}, trace {trace}: the approved trace (black), this run (blue) and the "
               f"tube (green: ±{moved[0]['time_tolerance_s'] * 1e3:g} ms and the value "
               "tolerance around the approved trace). "
               + (f"Left the tube: {', '.join(left)}; the dashed line marks the first exit, "
                  "the right-hand axes the close-up around it." if left else
                  "It moved, but stayed inside its tube."))
    return Plot(f"tube-{trace}", f"Trace baseline: {trace}", caption, draw, 0.6 + 1.7 * rows)
