"""The real-backhoe features (``reference_data/backhoe/features.toml``) held against a run.

The thesis reports a few features of the real John Deere 4410/47 backhoe in words
(Driscoll 2005, Figs. 57-58 and p. 92): the cap pressure stays near zero while lowering,
never exceeds 500 psi, the boom rings at 4.7 Hz after a stop ...  :func:`load_features`
reads them with their quotes, pages and bands (unknown keys are errors);
:func:`evaluate_features` holds each against the metrics of a run's experiments and returns
the plain records results.json carries as ``reference_features`` (schema 2).  The runner
calls it; the report only shows the records.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from hilqual._toml import read_toml
from hilqual.errors import CatalogueError

__all__ = ["Feature", "features_file", "load_features", "in_band", "band_text",
           "evaluate_features", "id_matches", "first_number", "sweep_index"]


def features_file() -> Path:
    """The repository's feature file, ``reference_data/backhoe/features.toml``."""
    # imported here: hilqual.qualify.reference reads traces (pandas, scipy), which the
    # report, a user of band_text and first_number, need not load
    from hilqual.qualify.reference import BACKHOE_DATA

    return BACKHOE_DATA / "features.toml"

_FEATURE_KEYS = {"id", "figure", "page", "page_note", "quote", "summary", "value", "unit",
                 "band", "reason", "metric", "experiments", "at", "kind"}
_FEATURE_REQUIRED = {"id", "figure", "quote", "summary", "value", "unit", "band", "reason",
                     "metric", "experiments", "kind"}
_BAND_KEYS = ("at_most", "at_least", "between", "approx")


@dataclass(frozen=True)
class Feature:
    """A feature of the real backhoe as the thesis states it (one ``[[feature]]``).

    ``value`` is in ``unit`` as the thesis writes it (psi, Hz, V); ``band`` is how the
    emulation's metric (same unit) is held against it.
    """

    id: str
    figure: str
    quote: str
    summary: str
    value: float
    unit: str
    band: dict
    reason: str
    metric: str
    experiments: tuple[str, ...]
    kind: str
    page: int | None = None
    page_note: str = ""
    at: dict | None = None

    @property
    def where(self) -> str:
        """Figure and page as a reader cites them."""
        if self.page:
            return f"{self.figure}, p. {self.page}"
        return f"{self.figure} ({self.page_note})" if self.page_note else self.figure


def load_features(path: str | Path | None = None) -> tuple[Feature, ...]:
    """Load ``features.toml`` (default: :func:`features_file`); unknown keys are errors.

    Raises
    ------
    CatalogueError
        Syntax error, unknown or missing key, duplicate id, unknown band or kind; the
        message names the file and the key.
    """
    path = Path(features_file() if path is None else path)
    data = read_toml(path, what="backhoe features", error=CatalogueError)
    if data.get("schema") != 1 or set(data) - {"schema", "feature"}:
        raise CatalogueError("expected schema = 1 and [[feature]] tables only", file=str(path))
    features, seen = [], set()
    for n, raw in enumerate(data.get("feature", [])):
        features.append(_feature(raw, path, f"feature[{n}]", seen))
    return tuple(features)


def _feature(raw: dict, path: Path, key: str, seen: set) -> Feature:
    unknown = set(raw) - _FEATURE_KEYS
    missing = _FEATURE_REQUIRED - set(raw)
    if unknown or missing:
        problem = (f"unknown key {sorted(unknown)[0]!r}" if unknown
                   else f"missing key {sorted(missing)[0]!r}")
        raise CatalogueError(problem, file=str(path), key=key)
    if raw["id"] in seen:
        raise CatalogueError(f"duplicate feature id {raw['id']!r}", file=str(path), key=key)
    if raw["kind"] not in ("fidelity", "context"):
        raise CatalogueError("kind must be 'fidelity' or 'context'", file=str(path),
                             key=f"{key}.kind")
    if not isinstance(raw["band"], dict) or not any(k in raw["band"] for k in _BAND_KEYS):
        raise CatalogueError(f"band must have one of {', '.join(_BAND_KEYS)}", file=str(path),
                             key=f"{key}.band")
    seen.add(raw["id"])
    return Feature(**{**raw, "value": float(raw["value"]),
                      "experiments": tuple(raw["experiments"])})


def in_band(value: float, band: dict) -> bool:
    """``value`` inside a band of features.toml (``value`` in the feature's unit)."""
    if "at_most" in band:
        return value <= band["at_most"]
    if "at_least" in band:
        return value >= band["at_least"]
    if "between" in band:
        low, high = band["between"]
        return low <= value <= high
    if "approx" in band:
        width = band.get("absolute", abs(band["approx"]) * band.get("tolerance", 0.0))
        return abs(value - band["approx"]) <= width
    raise ValueError(f"unknown band {band!r}")


def band_text(band: dict, unit: str) -> str:
    """A band as a reader writes it (``≤ 500 psi``, ``4.7 Hz ± 15 %``)."""
    if "at_most" in band:
        return f"≤ {band['at_most']:g} {unit}"
    if "at_least" in band:
        return f"≥ {band['at_least']:g} {unit}"
    if "between" in band:
        return f"{band['between'][0]:g} … {band['between'][1]:g} {unit}"
    if "absolute" in band:
        return f"{band['approx']:g} ± {band['absolute']:g} {unit}"
    return f"{band['approx']:g} {unit} ± {100 * band.get('tolerance', 0):g} %"


def id_matches(exp_id: str, prefix: str) -> bool:
    """``exp_id`` is ``prefix`` or begins with it and a separator (``B6`` ~ ``B6-boom-stop``)."""
    return exp_id == prefix or exp_id.startswith(prefix + "-") or exp_id.startswith(prefix + "_")


def first_number(text: Any) -> float | None:
    """The first number written in ``text`` (``"250 kg*m^2"`` -> 250.0), or None."""
    match = re.search(r"[-+]?\d+(\.\d*)?([eE][-+]?\d+)?", str(text))
    return float(match.group(0)) if match else None


def sweep_index(experiment: dict, key: str, value: Any) -> int | None:
    """Index of the sweep point of a results.json entry where ``key`` equals ``value``.

    The sweep values are compared by their first number (``"250 kg*m^2"`` = ``250``).
    """
    values = (experiment.get("sweep") or {}).get(key)
    want = first_number(value)
    if not isinstance(values, list) or want is None:
        return None
    for index, written in enumerate(values):
        got = first_number(written)
        if got is not None and math.isclose(got, want, rel_tol=1e-6):
            return index
    return None


def _measured(feature: Feature, experiment: dict):
    """(found, value) of the feature's metric in one results.json entry."""
    metric = (experiment.get("metrics") or {}).get(feature.metric)
    if not isinstance(metric, dict):
        return False, None
    value = metric.get("value")
    if feature.at is not None:
        index = sweep_index(experiment, feature.at["key"], feature.at["value"])
        if index is None or not isinstance(value, list) or index >= len(value):
            return False, None
        value = value[index]
    elif isinstance(value, list):
        return False, None
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    return True, (float(value) if ok else None)


def _record(feature: Feature, experiment: str, measured, verdict: str, note: str = "") -> dict:
    return {"feature": feature.id, "experiment": experiment, "metric": feature.metric,
            "measured": measured, "unit": feature.unit, "band": dict(feature.band),
            "verdict": verdict, "source": feature.where, "summary": feature.summary,
            "quote": feature.quote, "value": feature.value, "reason": feature.reason,
            "kind": feature.kind, "at": feature.at, "note": note}


def evaluate_features(experiments: Sequence[dict],
                      features: Sequence[Feature] | None = None) -> list[dict]:
    """Hold each real-backhoe feature against the metric of the experiments it names.

    Parameters
    ----------
    experiments : list of dict
        Experiment entries of results.json (``id``, ``figures``, ``metrics`` with ``value``
        in the unit of the metric's name, e.g. ``peak_pressure_cap_psi`` [psi]; ``sweep``).
    features : sequence of Feature, optional
        Default: :func:`load_features` of the repository's file.

    Returns
    -------
    list of dict
        One record per (feature, matching experiment): ``feature`` (id), ``experiment``,
        ``metric``, ``measured`` (the metric's first-seed value, or None), ``unit``,
        ``band``, ``verdict`` (``pass`` | ``fail`` | ``missing`` | ``context``), ``source``
        (figure and page), and ``summary``, ``quote``, ``value``, ``reason``, ``kind``,
        ``at``, ``note`` for the reader.  An experiment matches when its id begins with one
        of the feature's figure ids or its ``figures`` name one (R14 is measured by
        ``R1-rig-facts``); with ``at``, the value is read at that sweep point.  A feature no
        experiment measured gives one ``missing`` record with an empty ``experiment``.
    """
    features = load_features() if features is None else features
    records = []
    for feat in features:
        found = False
        for exp in experiments:
            if not any(id_matches(exp.get("id", ""), p) or p in (exp.get("figures") or [])
                       for p in feat.experiments):
                continue
            matched, measured = _measured(feat, exp)
            if not matched:
                continue
            found = True
            if feat.kind == "context":
                verdict = "context"
            elif measured is None or not math.isfinite(measured):
                verdict = "missing"
            else:
                verdict = "pass" if in_band(measured, feat.band) else "fail"
            records.append(_record(feat, exp["id"], measured, verdict))
        if not found:
            records.append(_record(
                feat, "", None, "missing",
                note=f"no experiment {'/'.join(feat.experiments)} with metric {feat.metric} "
                     "in this run"))
    return records
