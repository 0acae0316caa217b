"""A trace against its baseline: one tube per compared signal (:mod:`hilqual.metrics.tube`).

:func:`compare_trace` compares a run's trace file with a reference trace file (the approved
run's, or another run's for ``hilqual compare``), signal by signal, and returns one plain
entry per signal -- what results.json, junit.xml, the summary and the report show::

    {"trace": "B6-boom-stop-inertia_p1", "signal": "pressure_b_pa", "unit": "Pa",
     "status": "pass" | "fail" | "not compared", "reason": "...",
     "reference": "<the reference trace file>", "reference_run_id": "...",
     "time_tolerance_s": 0.01, "value_tolerance": 27579.0, "nrmse_pct": 0.0,
     "identical": true, "first_exit_s": null, "first_exit_value": null,
     "first_exit_reference": null, "first_exit_edge": null, "first_exit_side": "",
     "max_excess": 0.0, "max_excess_s": null, "n_outside": 0, "outside_pct": 0.0}

A signal is *not compared* (never a failure) when there is nothing like to compare: no
reference trace, a reference at another seed or sweep point, or of another experiment file
(the run is then another experiment: approve a run to renew the baseline), or a column
missing from either trace (a default column the rig does not write is left out silently).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from hilqual.baselines.tolerances import BaselineSpec
from hilqual.columns import TIME_COLUMN
from hilqual.errors import HilqualError
from hilqual.units import PSI_PA

__all__ = ["compare_trace", "not_compared", "LIKE_KEYS"]

#: identity keys (:func:`hilqual.suite.runner.trace_identity`) that must agree for two traces
#: to be compared: the same experiment file, at the same noise seed and sweep point
LIKE_KEYS = {"experiment_sha256": "another version of the experiment file",
             "seed": "another noise seed", "point_values": "another sweep point"}


def not_compared(trace: str, signal: str, reason: str, reference: Path | None = None) -> dict:
    """The entry of a signal that could not be compared, saying why."""
    return {"trace": trace, "signal": signal, "status": "not compared", "reason": reason,
            "reference": None if reference is None else str(reference)}


def _unlike(run_identity: dict, reference_identity: dict) -> str:
    for key, what in LIKE_KEYS.items():
        if key in run_identity and key in reference_identity \
                and run_identity[key] != reference_identity[key]:
            return (f"the reference was recorded with {what} ({key} {reference_identity[key]!r}, "
                    f"this run {run_identity[key]!r})")
    return ""


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _shown(value: float, unit: str) -> str:
    """A value as the summary shows it: pressures in psi, the rest in their SI unit."""
    if unit == "Pa":
        return f"{value / PSI_PA:.1f} psi"
    return f"{value:.4g} {unit}".rstrip()


def _reason(tube, unit: str, identical: bool) -> str:
    tolerance = f"tube ±{tube.time_tolerance * 1e3:g} ms, ±{_shown(tube.value_tolerance, unit)}"
    moved = f"; NRMSE {tube.nrmse_pct:.3g} %" if math.isfinite(tube.nrmse_pct) else ""
    if tube.passed:
        return "identical to the reference" if identical else f"inside the {tolerance}{moved}"
    side = tube.first_exit_side
    if side in ("above", "below"):
        side = (f"{_shown(abs(tube.first_exit_value - tube.first_exit_edge), unit)} {side} the "
                f"tube: {_shown(tube.first_exit_value, unit)}, reference "
                f"{_shown(tube.first_exit_reference, unit)}")
    return (f"leaves its tube at t = {tube.first_exit_s:.3f} s ({side}; {tolerance}); "
            f"{tube.n_outside} samples outside{moved}")


def _entry(trace: str, signal: str, unit: str, reference: Path, reference_run: str,
           tube, identical: bool) -> dict:
    return {"trace": trace, "signal": signal, "unit": unit,
            "status": "pass" if tube.passed else "fail",
            "reason": _reason(tube, unit, identical),
            "reference": str(reference), "reference_run_id": reference_run,
            "time_tolerance_s": tube.time_tolerance, "value_tolerance": tube.value_tolerance,
            "nrmse_pct": _finite(tube.nrmse_pct), "identical": identical,
            "first_exit_s": _finite(tube.first_exit_s),
            "first_exit_value": _finite(tube.first_exit_value),
            "first_exit_reference": _finite(tube.first_exit_reference),
            "first_exit_edge": _finite(tube.first_exit_edge),
            "first_exit_side": tube.first_exit_side, "max_excess": _finite(tube.max_excess),
            "max_excess_s": _finite(tube.max_excess_s), "n_outside": tube.n_outside,
            "outside_pct": tube.outside_pct}


def _identical(t_run, y_run, t_ref, y_ref) -> bool:
    """The run's values are the reference's as stored (a float32 column: rounded alike)."""
    if t_run.shape != t_ref.shape or not np.array_equal(t_run, t_ref):
        return False
    if np.array_equal(y_ref.astype(np.float32).astype(float), y_ref, equal_nan=True):
        return np.array_equal(y_run.astype(np.float32), y_ref.astype(np.float32), equal_nan=True)
    return np.array_equal(y_run, y_ref, equal_nan=True)


def _read(path: Path, signals) -> tuple[Any, dict]:
    from hilqual.tracefile import read_trace_file, trace_file_metadata

    return read_trace_file(path, signals), trace_file_metadata(path)


def _signals(spec: BaselineSpec, run_columns, reference_columns) -> tuple[list[str], dict]:
    """(signals to compare, {signal: why not}) -- a default column the run lacks is left out."""
    chosen, skipped = [], {}
    for signal in spec.signals:
        if signal not in run_columns:
            if spec.named:
                skipped[signal] = "this run's trace has no such column"
        elif signal not in reference_columns:
            skipped[signal] = "the reference trace has no such column (approve a run to add it)"
        else:
            chosen.append(signal)
    return chosen, skipped


def compare_trace(run_trace: Path, reference: Path, spec: BaselineSpec, *,
                  name: str | None = None, like: bool = True) -> list[dict]:
    """Every signal of ``spec`` of ``run_trace`` against ``reference`` (see the module doc).

    ``name``: the trace's name in the entries (default the run trace's file stem); ``like``:
    compare only traces of the same experiment file, seed and sweep point (False: any two,
    as ``hilqual compare`` does).  Never raises for a file that cannot be read: its signals
    are not compared, saying why.
    """
    from hilqual.metrics.tube import tube_compare

    name = name or Path(run_trace).stem
    if not Path(reference).is_file():
        return [not_compared(name, s, "no reference trace (approve a run: hilqual approve "
                             "RUN_DIR)", reference) for s in spec.signals]
    try:
        run, run_meta = _read(Path(run_trace), spec.signals)
        ref, ref_meta = _read(Path(reference), spec.signals)
    except HilqualError as exc:
        return [not_compared(name, s, f"cannot be read: {exc}", reference) for s in spec.signals]
    unlike = _unlike(run_meta.get("identity") or {}, ref_meta.get("identity") or {}) \
        if like else ""
    signals, skipped = _signals(spec, run.columns, ref.columns)
    entries = [not_compared(name, s, why, reference) for s, why in skipped.items()]
    reference_run = str((ref_meta.get("identity") or {}).get("run_id") or "")
    t_run, t_ref = run[TIME_COLUMN].to_numpy(), ref[TIME_COLUMN].to_numpy()
    for signal in signals:
        if unlike:
            entries.append(not_compared(name, signal, unlike, reference))
            continue
        y_ref, y_run = ref[signal].to_numpy(), run[signal].to_numpy()
        tolerance = spec.value_tolerance(signal, y_ref)
        unit = (ref_meta.get("units") or {}).get(signal, "")
        try:
            tube = tube_compare(t_ref, y_ref, t_run, y_run, time_tolerance=spec.time_tolerance_s,
                                value_tolerance=tolerance, unit=unit, ref_name=signal,
                                run_name=signal)
        except HilqualError as exc:
            entries.append(not_compared(name, signal, f"cannot be compared: {exc}", reference))
            continue
        entries.append(_entry(name, signal, unit, Path(reference), reference_run, tube,
                              _identical(t_run, y_run, t_ref, y_ref)))
    return sorted(entries, key=lambda e: spec.signals.index(e["signal"]))
