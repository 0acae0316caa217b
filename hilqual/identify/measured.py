"""A figures file from measured metric values: identify a twin against a user's own rig.

A lab records the catalogue's experiments on its rig (``hilqual stimuli export``), runs the
suite on the recordings (``hilqual run-suite --rig traces:DIR``: the same metric code as the
twin, :mod:`hilqual.adapters.recorded`) and turns that run's ``results.json`` into a figures
file (``hilqual identify --figures-from RESULTS.json``): every fidelity check whose metric
was measured becomes an ``approx`` band around the measured value with the stated relative
``tolerance`` (an ``absolute`` one where the value is 0), one check per sweep point (``at``).
A value measured at several seeds is averaged (noise-averaged figures); a metric that was not
measured (NaN at every seed) keeps no check, and a fidelity row left without any check becomes
a ``context`` row, so a catalogue experiment on it cannot train or be judged.  Requirement
rows (K3, Q1, Q2, H1) and context rows are copied unchanged: a requirement is what the
emulator must do, not what the recorded rig did.  The file is validated by the figures
loader before it is written.  An identification spec names it with ``figures = "..."``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import tomlkit

from hilqual._toml import read_toml
from hilqual.errors import CatalogueError, InputError
from hilqual.fileio import read_json
from hilqual.qualify.figures import FIGURES_FILE, load_figures
from hilqual.results import results_from_document, schema2

__all__ = ["figures_from_results", "measured_values"]


def _mean(values: list) -> float | None:
    finite = [float(v) for v in values if isinstance(v, (int, float)) and math.isfinite(v)]
    return sum(finite) / len(finite) if finite else None


def _per_point(entry: dict) -> list[float | None] | None:
    """Seed-averaged values of one metric, one per sweep point (None: not measured)."""
    per_seed = entry.get("per_seed")
    if not per_seed:
        per_seed = [entry.get("value")]
    rows = [v if isinstance(v, list) else [v] for v in per_seed]
    if len({len(r) for r in rows}) != 1:
        return None
    return [_mean([row[k] for row in rows]) for k in range(len(rows[0]))]


def measured_values(document: dict, source: str) -> dict[tuple[str, str], list[tuple[dict | None, float, int]]]:
    """(figure, metric) → [(sweep point {key, value} or None, mean value, seeds), ...] of a
    results.json document."""
    if document.get("schema") != 2 or not isinstance(document.get("experiments"), list):
        raise InputError("not a results.json of schema 3 or 2 (hilqual run-suite)", file=source)
    found: dict[tuple[str, str], list] = {}
    for experiment in document["experiments"]:
        sweep = experiment.get("sweep") or {}
        points = _points(sweep)
        for criterion in experiment.get("criteria", []):
            metric = criterion.get("metric")
            entry = (experiment.get("metrics") or {}).get(metric)
            if not entry or (criterion.get("figure"), metric) in found:
                continue
            values = _per_point(entry)
            if values is None:
                continue
            seeds = len(entry.get("per_seed") or [1])
            rows = []
            for k, value in enumerate(values):
                if value is None:
                    continue
                point = points[k] if len(values) > 1 and k < len(points) else None
                rows.append((point, value, seeds))
            if rows:
                found[(criterion["figure"], metric)] = rows
    return found


def _points(sweep: dict) -> list[dict | None]:
    """The sweep points of a one-key sweep as {key, value} (a many-key sweep has none)."""
    if len(sweep) != 1:
        return []
    (key, values), = sweep.items()
    return [{"key": key, "value": v} for v in values]


def _inline(mapping: dict):
    table = tomlkit.inline_table()
    table.update(mapping)
    return table


def _check(metric: str, value: float, point, seeds: int, *, tolerance: float,
           absolute: float, regression: dict, label: str):
    band = {"approx": value, "tolerance": tolerance} if value != 0 else \
        {"approx": value, "absolute": absolute}
    check = tomlkit.table()
    check["metric"] = metric
    check["band"] = _inline(band)
    check["reason"] = (f"measured on {label}: {value:.6g}, mean of {seeds} seed(s); "
                       f"±{tolerance:.3g} relative (the tolerance stated when the file was made)")
    if point is not None:
        check["at"] = _inline(point)
    check["regression"] = _inline(regression)
    return check


def figures_from_results(results: str | Path, out: str | Path, *, tolerance: float = 0.02,
                         absolute: float = 1e-9, base: str | Path | None = None) -> Path:
    """Write a figures file of measured bands (module docstring) and return its path.

    Parameters
    ----------
    results : a results.json (schema 3, or 2) of a run on the recorded rig (or any rig).
    out : the figures file to write (TOML); it must not exist yet.
    tolerance : relative half-width of each band (0.02 = ±2 %).
    absolute : half-width where a measured value is exactly 0 [metric unit].
    base : the figures file whose rows are copied (default the thesis's).

    Raises
    ------
    InputError
        Unreadable or wrong results file, bad tolerance, an existing ``out``.
    """
    results, out = Path(results), Path(out)
    if not (0 < tolerance < 1) or not (absolute > 0):
        raise InputError(f"the tolerance must be in (0, 1) and absolute > 0, got {tolerance}, "
                         f"{absolute}", key="--tolerance")
    if out.exists():
        raise InputError("the figures file exists already; give another path", file=str(out))
    try:
        document = read_json(results)
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read the results: {exc}", file=str(results)) from None
    if isinstance(document, dict) and document.get("schema") == 3:
        document = schema2(results_from_document(document, results))
    measured = measured_values(document, str(results))
    base = Path(base) if base else FIGURES_FILE
    raw = read_toml(base, what="reference figures", error=CatalogueError)
    rig = document.get("rig", {})
    label = (f"{rig.get('description') or rig.get('name', 'the rig')} "
             f"(run {document.get('run_id', '?')}, {results.name})")
    rows = []
    for row in raw.get("row", []):
        rows.append(_row(row, measured, label=label, tolerance=tolerance, absolute=absolute))
    new = tomlkit.document()
    new.add(tomlkit.comment(f"Figures measured on {label}; made by hilqual identify "
                            f"--figures-from with a ±{tolerance:.3g} relative tolerance, rows "
                            f"copied from {base.name}."))
    new["schema"] = 1
    array = tomlkit.aot()
    for row in rows:
        array.append(row)
    new["row"] = array
    text = tomlkit.dumps(new)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    try:
        load_figures(tmp)
    except CatalogueError:
        tmp.unlink()
        raise
    tmp.replace(out)
    return out


def _row(row: dict, measured: dict, *, label: str, tolerance: float, absolute: float):
    copy: dict[str, Any] = {k: v for k, v in row.items() if k != "check"}
    if row.get("kind") != "fidelity":
        copy["check"] = row.get("check", [])
        return _table(copy)
    checks, seen = [], set()
    for check in row.get("check", []):
        metric = check["metric"]
        if metric in seen or (row["id"], metric) not in measured:
            continue
        seen.add(metric)
        for point, value, seeds in measured[(row["id"], metric)]:
            checks.append(_check(metric, value, point, seeds, tolerance=tolerance,
                                 absolute=absolute, regression=check["regression"], label=label))
    if checks:
        copy["note"] = (f"{row.get('note', '')} Bands measured on {label}.").strip()
        copy["check"] = checks
    else:
        copy["kind"] = "context"
        copy["note"] = (f"{row.get('note', '')} Not measured on {label}: no check.").strip()
    return _table(copy)


def _table(mapping: dict):
    table = tomlkit.table()
    for key, value in mapping.items():
        if key == "check":
            array = tomlkit.aot()
            for check in value:
                array.append(check if isinstance(check, tomlkit.items.Table) else _plain(check))
            if value:
                table["check"] = array
        elif isinstance(value, dict):
            table[key] = _inline(value) if key != "requirement" else value
        else:
            table[key] = value
    return table


def _plain(check: dict):
    table = tomlkit.table()
    for key, value in check.items():
        table[key] = _inline(value) if isinstance(value, dict) else value
    return table
