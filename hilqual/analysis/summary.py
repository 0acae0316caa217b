"""One experiment's linear analysis as a plain document (what ``hilqual linearize`` prints).

``{"experiment", "at_s", "window_s", "samples", "operating_point", "modes", "deadbeat_modes",
"motor_hose", "margins", "bandwidth_90deg_hz" (chirp experiments), "sensitivities"
(on request)}``; every number SI with its unit in its name, NaN written ``null``.
"""

from __future__ import annotations

import math
from typing import Any

from hilqual.analysis.ensemble import (
    SAMPLES,
    WINDOW_S,
    averaged_bandwidth_90deg_hz,
    window_margins,
    motor_hose_summary,
    window_models,
)
from hilqual.analysis.modes import modes
from hilqual.analysis.sensitivity import sensitivities

__all__ = ["default_time", "chirp_bandwidth_specs", "analysis_document", "OPERATING_STATES"]

#: states shown with the operating point
OPERATING_STATES = ("speed_a_rad_s", "pressure_hose_a_pa", "torque_a_nm", "speed_b_rad_s", "pressure_hose_b_pa",
                    "torque_b_nm", "oil_temp_c", "env_boom_angle_rad", "env_velocity_m_s")
#: the operating time defaults to this long before an experiment's first event [s]
BEFORE_FIRST_EVENT_S = 0.02


def _signals(experiment):
    for port in (experiment.ports.a, experiment.ports.b):
        if getattr(port, "reference", None) is not None:
            yield port.reference
    if experiment.valve is not None:
        yield experiment.valve.command


def default_time(experiment) -> float:
    """Just before the first change of a reference or the valve command [s]; else mid-run."""
    events = [t for signal in _signals(experiment) for t in signal.times() if t > 0.0]
    if events:
        return max(min(events) - BEFORE_FIRST_EVENT_S, 0.0)
    return experiment.duration / 2.0


def chirp_bandwidth_specs(experiment) -> list[tuple[str, str, str]]:
    """(metric name, input column, output column) of the experiment's −90° chirp metrics."""
    return [(m.name, m.input, m.output) for m in experiment.metrics
            if m.kind == "chirp" and m.name.startswith("bandwidth_90deg") and m.input and m.output]


def _finite(value: float):
    return float(value) if math.isfinite(value) else None


def _operating(window) -> dict:
    model = window.models[-1]
    values = dict(zip(model.state_names, model.state_values))
    return {"stuck": {"a": model.stuck[0], "b": model.stuck[1]},
            "states": {n: float(values[n]) for n in OPERATING_STATES if n in values}}


def analysis_document(experiment, rig, scenario, *, at: float, tables, seed: int = 0,
                      window_s: float = WINDOW_S, samples: int = SAMPLES,
                      sensitivity: bool = False) -> dict[str, Any]:
    """Modes, motor-hose modes, margins, bandwidths and (optionally) sensitivities."""
    window = window_models(rig, scenario, at, window_s=window_s, samples=samples, tables=tables, seed=seed)
    model = window.models[-1]
    summaries = {port: motor_hose_summary(window.models, port) for port in ("a", "b")}
    mode_entries, deadbeat = _mode_list_with(model, summaries)
    document: dict[str, Any] = {
        "experiment": experiment.id, "at_s": window.at_s, "window_s": window_s, "samples": len(window.models),
        "period_s": model.period_s, "operating_point": _operating(window), "modes": mode_entries,
        "deadbeat_modes": deadbeat, "motor_hose": {p: s.as_dict() for p, s in summaries.items()},
        "margins": {name: m.as_dict() for name, m in window_margins(window.points).items()},
    }
    specs = chirp_bandwidth_specs(experiment)
    if specs:
        document["bandwidth_90deg_hz"] = _finite(averaged_bandwidth_90deg_hz(window.models, specs[0][1], specs[0][2]))
    if sensitivity:
        document["sensitivities"] = [s.as_dict() for s in sensitivities(
            rig, scenario, at, tables=tables, seed=seed, window_s=window_s, samples=samples)]
    return document


def _mode_list_with(model, summaries) -> tuple[list[dict], int]:
    """The model's modes as dicts, the ports' motor-hose modes marked (matched by eigenvalue)."""
    mode_list, deadbeat = modes(model)
    out = []
    for mode in mode_list:
        entry = mode.as_dict()
        for port, summary in summaries.items():
            if summary.at is not None and abs(summary.at.z - mode.z) < 1e-12:
                entry["motor_hose"] = port
        out.append(entry)
    return out, deadbeat
