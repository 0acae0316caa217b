"""An experiment's linear analysis as the report shows it: pole map, motor-hose modes, margins.

Read from the experiment entry's ``linear_analysis`` (the document of
:func:`hilqual.analysis.summary.analysis_document`, written by ``run-suite --linear``; or
``{"error": text}``); nothing is linearised here.  Entries without one show nothing.
"""

from __future__ import annotations

import math

from hilqual.report.plots import Plot, message_plot
from hilqual.report.verdicts import DASH

__all__ = ["linear_section"]

#: height of the pole map in the report [in]
POLE_MAP_HEIGHT_IN = 3.4


def _num(value, spec: str) -> str:
    if value is None or not isinstance(value, (int, float)) or not math.isfinite(value):
        return DASH
    return format(value, spec)


def _motor_hose_rows(document: dict) -> list[dict]:
    rows = []
    for port, s in (document.get("motor_hose") or {}).items():
        if not isinstance(s, dict):
            continue
        f_low, f_high = (s.get("frequency_range_hz") or [None, None])[:2]
        z_low, z_high = (s.get("damping_range") or [None, None])[:2]
        rows.append({"port": str(port), "frequency": _num(s.get("median_frequency_hz"), ".2f"),
                     "damping": _num(s.get("median_damping_ratio"), ".3f"),
                     "range": f"{_num(f_low, '.2f')} … {_num(f_high, '.2f')} Hz, "
                              f"ζ {_num(z_low, '.3f')} … {_num(z_high, '.3f')}",
                     "absent": _num(100.0 * s["absent_share"], ".0f") + " %"
                     if isinstance(s.get("absent_share"), (int, float)) else DASH})
    return rows


def _margin_rows(document: dict) -> list[dict]:
    rows = []
    for name, m in (document.get("margins") or {}).items():
        if not isinstance(m, dict):
            continue
        delay = m.get("delay_margin_s")
        unstable = m.get("unstable_open_loop") or []
        rows.append({"loop": str(name), "gain": _num(m.get("gain_margin_db"), ".1f") + " dB",
                     "phase": _num(m.get("phase_margin_deg"), ".0f") + "°",
                     "crossover": _num(m.get("crossover_hz"), ".2f") + " Hz",
                     "delay": _num(None if delay is None else 1e3 * delay, ".1f") + " ms",
                     "note": "open loop grows in " + ", ".join(map(str, unstable)) if unstable else ""})
    return rows


def _drawable(document: dict) -> str:
    """Why ``document`` cannot be drawn as a pole map ("" when it can)."""
    for key in ("at_s", "period_s"):
        if not isinstance(document.get(key), (int, float)):
            return f"linear_analysis has no number {key!r}"
    for mode in document["modes"]:
        s = mode.get("s_per_s") if isinstance(mode, dict) else None
        if not (isinstance(s, list) and len(s) == 2 and all(isinstance(v, (int, float)) for v in s)):
            return "a mode of linear_analysis has no s_per_s [re, im]"
        if mode.get("motor_hose") and not all(isinstance(mode.get(k), (int, float))
                                              for k in ("frequency_hz", "damping_ratio")):
            return "a motor-hose mode of linear_analysis has no frequency or damping ratio"
    return ""


def _pole_map(exp_id: str, document: dict) -> Plot:
    def draw(fig):
        # imported here: hilqual.analysis loads the engine, scipy.signal and python-control
        # (about 1.3 s), which a report without a linear analysis does not need
        from hilqual.analysis.plots import draw_pole_map

        fig.set_layout_engine("constrained")
        draw_pole_map(fig, document)

    return Plot(f"{exp_id}-poles", "Pole map",
                f"Poles of the closed loop linearised at {document['at_s']:.3f} s (s = ln z / T): "
                "motor-hose modes marked, dotted lines of constant damping ratio.",
                draw, POLE_MAP_HEIGHT_IN)


def linear_section(exp: dict) -> dict | None:
    """``{"at", "bandwidth", "motor_hose", "margins", "error", "plots"}`` or None."""
    document = exp.get("linear_analysis")
    if not isinstance(document, dict):
        return None
    if document.get("error") or not isinstance(document.get("modes"), list):
        text = str(document.get("error") or "the linear analysis recorded no modes")
        return {"at": DASH, "bandwidth": DASH, "motor_hose": [], "margins": [], "error": text,
                "plots": [message_plot(f"{exp['id']}-poles", "Pole map", f"No linear analysis: {text}")]}
    why = _drawable(document)
    plots = [message_plot(f"{exp['id']}-poles", "Pole map", f"No pole map: {why}") if why
             else _pole_map(str(exp["id"]), document)]
    return {"at": _num(document.get("at_s"), ".3f") + " s",
            "bandwidth": _num(document.get("bandwidth_90deg_hz"), ".2f") + " Hz"
            if "bandwidth_90deg_hz" in document else "",
            "motor_hose": _motor_hose_rows(document), "margins": _margin_rows(document),
            "error": "", "plots": plots}
