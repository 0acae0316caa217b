"""The report's plots: drawing functions that fill a matplotlib ``Figure`` (one SVG each).

Every plot is a :class:`Plot`: a title, a caption and ``draw(fig)``.  Signals are shown in the
units a fluid-power engineer reads (psi, normalized speed 1 = 3000 rpm, gpm, V, N·m), with
the quantity and the unit on every axis ("pressure [psi]"); the traces are SI
(docs/CONTRACTS.md) and are converted here with :mod:`hilqual.units`, each column's quantity
and shown unit those of its suffix (:data:`hilqual.columns.COLUMN_SUFFIXES`).  Legends stand to the
right of the axes, never over the data.  Long traces are reduced to a min/max envelope of a
few hundred points per line, which keeps every peak visible and the files small.  User text
(titles, notes) never enters a plot: plots carry ids and column names only, and mathtext is
off.  Nothing here computes a metric: frequency responses, settling times, bands and health
ranges are read from what the run wrote (:mod:`hilqual.report.run`).  The plots across
sweep points, reference traces and runs are in :mod:`hilqual.report.series`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from hilqual.columns import ColumnSuffix, column_suffix
from hilqual.report.lazytrace import TraceShape, frame_of, shape_of
from hilqual.units import convert

__all__ = ["Plot", "StepMarks", "display_signal", "axis_label", "signal_label", "envelope",
           "margins", "legend_outside", "controlled_signals", "time_trace", "bode_plot",
           "message_plot", "RC_PARAMS", "COLORS", "plain_formatter", "TRACE_COLUMNS_USED",
           "LEGEND_IN",
           "PLAIN"]  # noqa: F822 - made by __getattr__ at its first use

MAX_POINTS = 400                  # points per plotted line (min/max envelope of 200 buckets)
MAX_STEPS_MARKED = 6              # steps whose settling band is drawn
LEGEND_IN = 2.3                   # room for the legends right of the axes [in]
HEALTH_COLOR = "#d62728"

RC_PARAMS = {
    "svg.fonttype": "none", "pdf.fonttype": 42, "ps.fonttype": 42, "text.parse_math": False,
    "font.family": "DejaVu Sans", "font.size": 8.0, "axes.titlesize": 8.5,
    "axes.labelsize": 8.0, "legend.fontsize": 7.0, "xtick.labelsize": 7.0,
    "ytick.labelsize": 7.0, "lines.linewidth": 0.9, "axes.grid": True, "grid.alpha": 0.3,
    "axes.spines.top": False, "axes.spines.right": False, "svg.hashsalt": "hilqual",
    "path.simplify": True,
    # no tick marks (the grid shows where the ticks are): each mark is an SVG <use> element
    # (xtick.major.bottom would hide the labels too)
    "xtick.bottom": False, "ytick.left": False,
    # titles at the top of their axes: the automatic position measures the x axis (its tick
    # labels) of every titled axes at each draw, a seventh of a plot's time, and puts the
    # title there anyway (no tick labels above the axes; the report's 37 plots the same)
    "axes.titley": 1.0,
}
COLORS = {"reference": "#444444", "a": "#1f5fa8", "b": "#c0392b", "cmd": "#7d3c98",
          "band": "#2e8b57", "ref_trace": "#111111", "emu": "#e67e22"}


@functools.lru_cache(maxsize=None)
def plain_formatter():
    """The tick formatter writing a value as ``%g`` does (made at its first use: reading a
    run folder and fingerprinting its plots imports no matplotlib)."""
    import matplotlib.ticker

    return matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}")


def __getattr__(name: str):
    if name == "PLAIN":   # the module's constant of old, made when first asked for
        return plain_formatter()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

_KINDS = {"ref_pressure": "pressure reference", "ref_speed": "speed reference",
          "pressure_true": "pressure (true)", "pressure_hose": "pressure (hose)",
          "pressure": "pressure (sensor)", "speed_meas": "speed (amplifier)",
          "speed": "speed (true shaft)", "torque_cmd": "torque command",
          "torque_amp": "torque (amplifier)", "torque": "torque (applied)", "flow": "flow"}
_PORT_NAMES = {"a": "A (rod)", "b": "B (cap)"}


@dataclass
class Plot:
    """One plot of the report."""

    key: str
    title: str
    caption: str
    draw: Callable = field(repr=False)
    height_in: float = 3.0


@dataclass
class StepMarks:
    """What a step metric used, to draw on the trace.

    ``band``: the settling band [fraction of the step] (None: not recorded, not drawn);
    ``settled``: ``(t_step [s], settling time [s], metric name)`` from results.json;
    ``columns``: the output columns the step metrics used (empty: not recorded, then the
    band is drawn on every controlled signal); ``note``: what the caption adds.
    """

    band: float | None = None
    settled: list[tuple[float, float, str]] = field(default_factory=list)
    columns: frozenset = frozenset()
    note: str = ""


def _quantity(column: str) -> ColumnSuffix | None:
    """The column's suffix entry (:data:`hilqual.columns.COLUMN_SUFFIXES`) if the report names
    its quantity."""
    found = column_suffix(column)
    return found if found is not None and found.quantity is not None else None


def display_signal(column: str, values: np.ndarray) -> np.ndarray:
    """SI trace values of ``column`` in the unit the report shows (psi, normalized, gpm)."""
    found = _quantity(column)
    if found is None or found.shown is None:
        return values
    return np.asarray(convert(values, found.unit, found.shown))


def axis_label(column: str) -> str:
    """The axis label of a column: quantity and display unit ("pressure [psi]")."""
    found = _quantity(column)
    if found is None:
        return column
    return f"{found.quantity} [{found.shown or found.symbol}]"


def signal_label(column: str) -> str:
    """A legend label for a trace column ("A (rod) pressure reference")."""
    parts = column.split("_")
    for n in range(1, len(parts) - 1):
        kind, port = "_".join(parts[:n]), parts[n]
        if port in _PORT_NAMES and kind in _KINDS:
            return f"{_PORT_NAMES[port]} {_KINDS[kind]}"
    if column == "valve_cmd_v":
        return "valve command"
    found = _quantity(column)
    name = column[:-len(found.suffix)] if found else column
    return name.replace("env_", "environment ").replace("_", " ")


def envelope(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS):
    """A min/max envelope of ``(t, y)`` with at most ``max_points`` points (NaN kept out)."""
    n = t.size
    if n <= max_points:
        return t, y
    buckets = max_points // 2
    size = int(math.ceil(n / buckets))
    pad = buckets * size - n
    tt = np.concatenate([t, np.full(pad, t[-1])]).reshape(buckets, size)
    yy = np.concatenate([y, np.full(pad, y[-1])]).reshape(buckets, size)
    with np.errstate(invalid="ignore"):
        i_lo = np.nanargmin(np.where(np.isnan(yy), np.inf, yy), axis=1)
        i_hi = np.nanargmax(np.where(np.isnan(yy), -np.inf, yy), axis=1)
    rows = np.arange(buckets)
    first, second = np.minimum(i_lo, i_hi), np.maximum(i_lo, i_hi)
    t_out = np.column_stack([tt[rows, first], tt[rows, second]]).ravel()
    y_out = np.column_stack([yy[rows, first], yy[rows, second]]).ravel()
    return t_out, y_out


def margins(fig, *, left_in: float = 0.75, right_in: float = LEGEND_IN, top_in: float = 0.3,
            bottom_in: float = 0.42, hspace_in: float = 0.45, rows: int = 1,
            wspace: float = 0.25, height_ratios=None) -> dict:
    """``gridspec_kw`` placing the axes with fixed margins [in] (legends in the right one).

    Fixed margins instead of constrained layout: the layout pass costs as much as the
    drawing, and the report draws many plots of the same shapes.
    """
    width, height = fig.bbox.width / fig.dpi, fig.bbox.height / fig.dpi
    usable = max(height - top_in - bottom_in, 0.5)
    axes_h = max((usable - hspace_in * (rows - 1)) / rows, 0.2)
    out = {"left": left_in / width, "right": 1 - right_in / width, "top": 1 - top_in / height,
           "bottom": bottom_in / height, "hspace": hspace_in / axes_h if rows > 1 else 0.0,
           "wspace": wspace}
    if height_ratios is not None:
        out["height_ratios"] = height_ratios
    return out


def legend_outside(ax, **kwargs) -> None:
    """The axes' legend right of it, top-aligned (nothing drawn over the data)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  borderaxespad=0.0, frameon=False, **kwargs)


def _has_data(shape: TraceShape, column: str) -> bool:
    return column in shape.with_data


def _varies(shape: TraceShape, column: str) -> bool:
    return column in shape.varying


#: port -> (reference column, achieved column) by control mode
_PORT_SIGNALS = {port: [(f"ref_pressure_{port}_pa", f"pressure_{port}_pa"),
                        (f"ref_speed_{port}_rad_s", f"speed_meas_{port}_rad_s")]
                 for port in ("a", "b")}
TRACE_COLUMNS_USED = sorted({c for pairs in _PORT_SIGNALS.values() for p in pairs for c in p}
                            | {"valve_cmd_v", "torque_cmd_a_nm", "torque_cmd_b_nm",
                               "pressure_a_pa", "pressure_b_pa", "env_*"})


def controlled_signals(frame) -> list[tuple[str, str, str]]:
    """``(port, reference column, achieved column)`` of every port that has a reference
    (``frame``: a trace frame, a :class:`~hilqual.report.lazytrace.Trace` or its shape)."""
    shape = frame if isinstance(frame, TraceShape) else shape_of(frame)
    return [(port, ref, ach) for port, pairs in _PORT_SIGNALS.items() for ref, ach in pairs
            if _has_data(shape, ref) and ach in shape.columns]


def step_times(t: np.ndarray, ref: np.ndarray) -> list[int]:
    """Indices of the jumps of a reference signal (steps, staircases), [] for smooth ones."""
    finite = np.isfinite(ref)
    if np.count_nonzero(finite) < 3:
        return []
    span = float(np.nanmax(ref) - np.nanmin(ref))
    if span <= 0:
        return []
    jumps = np.flatnonzero(np.abs(np.diff(np.where(finite, ref, np.nan))) > 0.1 * span)
    return [int(j) + 1 for j in jumps] if 0 < jumps.size <= 40 else []


def _panels(shape: TraceShape, signals) -> list[tuple[str, list]]:
    """Signals grouped by axis, and the port pressures when no port controls them."""
    groups: dict[str, list] = {}
    for port, ref_col, ach_col in signals:
        groups.setdefault(axis_label(ach_col), []).append((port, ref_col, ach_col))
    if axis_label("x_pa") not in groups:
        pressures = [(p, "", f"pressure_{p}_pa") for p in ("a", "b")
                     if _has_data(shape, f"pressure_{p}_pa")]
        if pressures:
            groups[axis_label("x_pa")] = pressures
    return list(groups.items())


def _command_panels(shape: TraceShape) -> list[tuple[str, list[str]]]:
    panels = []
    if _varies(shape, "valve_cmd_v"):
        panels.append((axis_label("valve_cmd_v"), ["valve_cmd_v"]))
    torques = [c for c in ("torque_cmd_a_nm", "torque_cmd_b_nm") if _varies(shape, c)]
    if torques:
        panels.append((axis_label("torque_cmd_a_nm"), torques))
    return panels


def _shade_health(axes, spans) -> None:
    """Shade the health problems' time ranges on every panel; label them on the first."""
    for n, ax in enumerate(axes):
        for k, (t0, t1, label) in enumerate(spans):
            ax.axvspan(t0, t1, color=HEALTH_COLOR, alpha=0.13, lw=0,
                       label=label if n == 0 and k == [s[2] for s in spans].index(label)
                       else None)


def _settling_bands(ax, t, ref_d, color, band: float) -> None:
    """Shade ±band·step around the level after each step of the reference."""
    steps = step_times(t, ref_d)
    bounds = steps + [t.size]
    for k, (i0, i1) in enumerate(zip(bounds[:-1], bounds[1:])):
        if k >= MAX_STEPS_MARKED:
            break
        level = ref_d[min(i1 - 1, t.size - 1)]
        size = abs(level - ref_d[i0 - 1]) if i0 > 0 else abs(level)
        if not np.isfinite(size) or size == 0:
            continue
        ax.fill_between([t[i0], t[min(i1, t.size) - 1]], level - band * size,
                        level + band * size, color=color, alpha=0.18, lw=0,
                        label=f"±{100 * band:g} % settling band" if k == 0 else None)


#: the quiet re-run drawn over the record: a thin dark line
QUIET_STYLE = {"color": "#222222", "lw": 0.6, "alpha": 0.9}


def _draw_signals(ax, t, frame, group, marks: StepMarks, quiet=None) -> None:
    marked = False
    for port, ref_col, ach_col in group:
        ax.plot(*envelope(t, display_signal(ach_col, frame[ach_col].to_numpy(float))),
                color=COLORS[port], label=signal_label(ach_col))
        if quiet is not None and ach_col in quiet.columns:
            ax.plot(*envelope(quiet["time_s"].to_numpy(float),
                              display_signal(ach_col, quiet[ach_col].to_numpy(float))),
                    **QUIET_STYLE, label="quiet re-run" if port == group[0][0] else None)
        if not ref_col:
            continue
        ref_d = display_signal(ref_col, frame[ref_col].to_numpy(float))
        ax.plot(*envelope(t, ref_d), color=COLORS[port], ls="--", lw=1.1, alpha=0.8,
                label=signal_label(ref_col))
        if not marks.columns or ach_col in marks.columns:
            marked = True
            if marks.band is not None:
                _settling_bands(ax, t, ref_d, COLORS[port], marks.band)
    for t_step, settle, name in marks.settled if marked else ():
        ax.axvline(t_step + settle, color=COLORS["band"], ls=":", lw=0.9,
                   label=f"{name} = {1000 * settle:.0f} ms" if len(marks.settled) < 4 else None)


def time_trace(trace, exp_id: str, marks: StepMarks | None = None,
               health_spans=(), quiet=None) -> Plot:
    """Reference and achieved signals, then the commands, one panel per quantity.

    ``trace``: a trace frame or a :class:`~hilqual.report.lazytrace.Trace` (read only when
    the plot is drawn).  ``health_spans``: ``(t_start [s], t_end [s], label)`` of the health
    problems, shaded.  ``quiet``: the quiet re-run's trace (H1, a frame or a Trace), its
    achieved signals drawn thin over the record's.
    """
    marks = marks or StepMarks()
    shape = shape_of(trace)
    signals = controlled_signals(shape)
    panels, commands = _panels(shape, signals), _command_panels(shape)
    n = max(len(panels) + len(commands), 1)

    def draw(fig):
        frame, quiet_frame = frame_of(trace), frame_of(quiet)
        t = frame["time_s"].to_numpy(float)
        axes = fig.subplots(n, 1, sharex=True, squeeze=False,
                            gridspec_kw=margins(fig, rows=n))[:, 0]
        for ax, (label, group) in zip(axes, panels):
            _draw_signals(ax, t, frame, group, marks, quiet_frame)
            ax.set_ylabel(label)
        for ax, (label, columns) in zip(axes[len(panels):], commands):
            for col in columns:
                port = col.split("_")[2] if col.startswith("torque") else "cmd"
                ax.plot(*envelope(t, frame[col].to_numpy(float)), color=COLORS[port],
                        lw=0.7, label=signal_label(col))
            ax.set_ylabel(label)
        _shade_health(axes, list(health_spans))
        for ax in axes:
            legend_outside(ax)
        axes[0].set_title(f"{exp_id}: reference and achieved" if signals else
                          f"{exp_id}: measured signals")
        axes[-1].set_xlabel("time [s]")

    return Plot(f"{exp_id}-trace", "Time traces",
                _trace_caption(marks, health_spans, quiet is not None), draw, 0.75 + 1.6 * n)


def _trace_caption(marks: StepMarks, health_spans, quiet: bool = False) -> str:
    text = ("Dashed: the reference the controller was given; solid: the achieved (measured) "
            "signal; speeds in normalized units (1 = 3000 rpm).")
    if marks.band is not None:
        text += (f" Shaded: the ±{100 * marks.band:g} % settling band the step metric "
                 "used (options.band of results.json), around the level after each step.")
    if marks.settled:
        text += " Dotted: the step plus the settling time the metric measured."
    if marks.note:
        text += " " + marks.note
    if quiet:
        text += (" Thin dark line: the quiet re-run (sensor noise, quantisation and gear ripple "
                 "off, the same controller tables): what is left is the loop's own motion, on "
                 "which H1's limit-cycle check is made; the rest of the record is noise and "
                 "forced ripple.")
    if health_spans:
        text += " Red shading: the time ranges of the health problems (H1) listed above."
    return text


def message_plot(key: str, title: str, text: str) -> Plot:
    """A panel that says why a plot is not there."""

    def draw(fig):
        ax = fig.subplots(gridspec_kw=margins(fig, top_in=0.05, bottom_in=0.05, right_in=0.2))
        ax.axis("off")
        ax.text(0.0, 0.5, text, fontsize=8, va="center", wrap=True)

    return Plot(key, title, text, draw, 0.6)


def _fmt(value: float) -> str:
    return f"{value:.3g} Hz" if np.isfinite(value) else "not reached"


def bode_plot(frf: dict, exp_id: str, input_column: str, output_column: str) -> Plot:
    """Magnitude, phase and coherence of a frequency-response file the runner wrote."""
    f, mag, ph = frf["frequency_hz"], frf["magnitude_db"], frf["phase_deg"]
    ok = frf["coherent"]
    f90, f3 = frf["bandwidth_90deg_hz"], frf["bandwidth_3db_hz"]
    name = f"{signal_label(output_column)} / {signal_label(input_column)}"

    def draw(fig):
        axes = fig.subplots(3, 1, sharex=True, gridspec_kw=margins(
            fig, rows=3, hspace_in=0.3, height_ratios=[3, 3, 1.4]))
        axes[0].semilogx(f, mag, color="#bbbbbb", lw=0.6, label="every bin")
        axes[0].semilogx(f[ok], mag[ok], ".-", ms=2, color=COLORS["a"], label="coherent bins")
        axes[1].semilogx(f, ph, color="#bbbbbb", lw=0.6)
        axes[1].semilogx(f[ok], ph[ok], ".-", ms=2, color=COLORS["a"])
        axes[1].axhline(-90.0, color=COLORS["band"], ls=":", lw=0.8, label="−90°")
        for value, label in ((f3, "−3 dB"), (f90, "−90°")):
            if np.isfinite(value):
                for ax in axes:
                    ax.axvline(value, color=COLORS["band"], lw=0.7, alpha=0.7)
                axes[0].plot([], [], color=COLORS["band"], lw=0.7,
                             label=f"{label} bandwidth {value:.3g} Hz")
        axes[2].semilogx(f, frf["coherence"], color="#555555")
        axes[2].set_ylim(0, 1.05)
        _span_coherent(axes[0], mag, ok, (0.0, -3.0), 3.0)
        _span_coherent(axes[1], ph, ok, (0.0, -90.0), 15.0)
        axes[0].set_ylabel("magnitude [dB]")
        axes[1].set_ylabel("phase [deg]")
        axes[2].set_ylabel("coherence [1]")
        axes[2].set_xlabel("frequency [Hz]")
        import matplotlib.ticker

        axes[2].xaxis.set_major_formatter(plain_formatter())
        axes[2].xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        for ax in axes[:2]:
            legend_outside(ax)
        axes[0].set_title(f"{exp_id}: {name} (H1 estimate)")

    caption = (f"Frequency response as the run recorded it ({output_column} over "
               f"{input_column}): −90° bandwidth {_fmt(f90)}, −3 dB bandwidth {_fmt(f3)}. "
               "Coloured: the bins coherent enough to count; grey: every bin (the magnitude "
               "and phase axes span the coloured bins, 0 dB, −3 dB, 0° and −90°: grey bins "
               "beyond them run off the axes).")
    return Plot(f"{exp_id}-bode-{output_column}", "Frequency response", caption, draw, 4.2)


def _span_coherent(ax, values, ok, always: tuple[float, ...], pad: float) -> None:
    """The y axis from the coherent bins' ``values`` and the levels ``always`` read against
    them, ``pad`` beyond (a non-coherent bin -- noise over a vanishing input -- can lie
    thousands of degrees away and would squash the curve the bandwidths are read from)."""
    shown = np.asarray(values, float)[np.asarray(ok, bool)]
    shown = np.concatenate([shown[np.isfinite(shown)], always])
    ax.set_ylim(shown.min() - pad, shown.max() + pad)
