"""The pole map of a linear analysis (for the report): s-plane, motor-hose modes marked.

Drawn from the plain document of :func:`hilqual.analysis.summary.analysis_document`, so a
report can draw it from what a run wrote.  ``s = ln(z)/T`` of every listed mode (both
members of a complex pair): real part [1/s] on a symmetric-log axis (the amplifier's fast
modes sit at −10³ 1/s), imaginary part as a frequency [Hz]; lines of constant damping
ratio; the loop margins as text.  No user text is drawn (ids and names only, mathtext off).
"""

from __future__ import annotations

import math

import matplotlib.ticker
import numpy as np
from matplotlib.figure import Figure

__all__ = ["pole_map", "draw_pole_map", "DAMPING_GUIDES"]

#: damping ratios drawn as guide lines [1]
DAMPING_GUIDES = (0.05, 0.1, 0.2, 0.5)
_COLORS = {"a": "#1f5fa8", "b": "#c0392b", "other": "#777777"}
_RC = {"text.parse_math": False}


def _poles(document: dict):
    for mode in document["modes"]:
        s = complex(*mode["s_per_s"])
        yield s, mode.get("motor_hose"), mode


def _margin_lines(document: dict) -> list[str]:
    lines = []
    for name, m in document.get("margins", {}).items():
        def fmt(v, spec):
            return "—" if v is None else format(v, spec)

        delay = None if m["delay_margin_s"] is None else m["delay_margin_s"] * 1e3
        lines.append(f"{name}: GM {fmt(m['gain_margin_db'], '.1f')} dB, PM {fmt(m['phase_margin_deg'], '.0f')}°,"
                     f" DM {fmt(delay, '.1f')} ms")
    return lines


def draw_pole_map(fig, document: dict) -> None:
    """Fill ``fig`` (a Figure or SubFigure) with the pole map of ``document``."""
    ax = fig.add_subplot(1, 1, 1)
    f_top = max([abs(s.imag) / (2 * math.pi) for s, _, _ in _poles(document)] + [10.0]) * 1.1
    x = -np.geomspace(0.1, 5000.0, 200)
    for zeta in DAMPING_GUIDES:  # Im s = -Re s * sqrt(1 - zeta^2) / zeta
        y = -x * math.sqrt(1 - zeta * zeta) / zeta / (2 * math.pi)
        ax.plot(x, y, color="#bbbbbb", lw=0.6, ls=":")
        ax.plot(x, -y, color="#bbbbbb", lw=0.6, ls=":")
        row = np.argmin(abs(y - (0.55 + 0.4 * zeta) * f_top))
        ax.annotate(f"ζ={zeta:g}", (x[row], y[row]), fontsize=6, color="#888888")
    for s, port, mode in _poles(document):
        color = _COLORS.get(port, _COLORS["other"])
        marker, size = ("X", 60) if port else ("x", 18)
        for im in {s.imag, -s.imag}:
            ax.scatter([s.real], [im / (2 * math.pi)], marker=marker, s=size, color=color, zorder=3)
        if port:
            ax.annotate(f"motor-hose {port}: {mode['frequency_hz']:.2f} Hz, ζ={mode['damping_ratio']:.3f}",
                        (s.real, s.imag / (2 * math.pi)), textcoords="offset points", xytext=(6, 6),
                        fontsize=7, color=color)
    ax.axvline(0.0, color="#444444", lw=0.8)
    ax.set_xscale("symlog", linthresh=10.0)
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    ax.set_ylim(-f_top, f_top)
    ax.set_xlabel("Re s [1/s]")
    ax.set_ylabel("Im s / 2π [Hz]")
    ax.set_title(f"{document['experiment']}: poles at {document['at_s']:.3f} s (period {document['period_s'] * 1e3:g} ms)")
    text = _margin_lines(document)
    if text:
        ax.text(0.01, 0.02, "\n".join(text), transform=ax.transAxes, fontsize=6.5, va="bottom",
                bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "#cccccc"})


def pole_map(document: dict, *, width_in: float = 6.5, height_in: float = 4.0) -> Figure:
    """A new matplotlib Figure with the pole map of ``document`` (no pyplot state)."""
    import matplotlib

    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(width_in, height_in), layout="constrained")
        draw_pole_map(fig, document)
    return fig
