"""What results.json says about a run besides its verdicts: the rig, its parameters and
hashes, the figures a rig or environment value was fitted to, the citations the models that
ran registered, and the real-backhoe features and reference comparisons (evaluated here by
:mod:`hilqual.qualify`; the report only reads them)."""

from __future__ import annotations

import hashlib
from pathlib import Path

from hilqual.suite.runner import file_sha256

__all__ = ["fitted_by_experiment", "rig_file_sha256", "rig_info", "registered_citations", "add_references",
           "rig_parameters"]


def fitted_by_experiment(experiments, rig) -> dict[str, dict[str, tuple[str, ...]]]:
    """experiment id -> {figure: rig and environment keys chosen with it}.

    ``rig``: the twin's rig file, or an adapter (only the simulated rigs' values -- the twin's,
    the servo-valve rig's and its bench's -- were chosen with figures; an FMU or a real rig's
    recordings predict or measure every figure)."""
    from hilqual.environments.base import REFERENCE_DIR, fitted_figures
    from hilqual.environments.dispatch import ENVIRONMENTS

    if hasattr(rig, "kind"):
        if rig.kind not in ("twin", "servo_valve"):  # the simulated rigs' values were chosen
            return {exp.id: {} for exp in experiments}
        rig = rig.parameters
    rig_fitted = rig.fitted_figures()
    out = {}
    for exp in experiments:
        merged = {k: tuple(v) for k, v in rig_fitted.items()}
        if exp.environment is not None:
            cls = ENVIRONMENTS[exp.environment.kind]
            env = fitted_figures(REFERENCE_DIR / cls.defaults_file, cls.sections,
                                 overridden=set(exp.environment.parameters))
            for figure, keys in env.items():
                merged[figure] = merged.get(figure, ()) + keys
        out[exp.id] = merged
    return out


def rig_file_sha256(adapter) -> str:
    """What a baseline must share: the twin's rig file as written, an FMU (its file), or the
    recordings of a trace folder (every file's hash)."""
    described = adapter.describe()
    if adapter.kind == "twin":
        return file_sha256(adapter.parameters.file)
    if adapter.kind == "recorded":
        digest = hashlib.sha256(described.get("sha256", "").encode())
        for name, entry in sorted(described.get("traces", {}).items()):
            digest.update(f"{name}:{entry['sha256']}".encode())
        return digest.hexdigest()
    return described.get("sha256", "")


def rig_info(adapter, rig_file_sha: str, overrides: dict) -> dict:
    """results.json's ``rig``: what ran, its hashes, and (the twin) every parameter."""
    described = adapter.describe()
    rig = adapter.parameters
    info = {"name": described.get("name", rig.name), "sha256": rig.sha256,
            "file": described.get("file", str(rig.file)), "file_sha256": rig_file_sha,
            "overrides": overrides, "adapter": adapter.kind,
            "description": described.get("description") or "",
            "parameters": rig_parameters(rig) if adapter.kind == "twin" else []}
    if adapter.kind == "twin":
        info["description"] = f"the simulated rig of {Path(rig.file).name}"
    if "traces" in described:
        info["traces"] = described["traces"]
    return info


def registered_citations(task_results) -> list[dict]:
    """The sources the models and metrics that ran registered (hilqual.citations)."""
    from hilqual import citations

    return citations.entries(key for r in task_results for key in r.citations)


def add_references(document: dict, run_dir: Path) -> None:
    """The real-backhoe features and reference-trace comparisons of the run (the report only
    reads them)."""
    from hilqual import citations
    from hilqual.qualify.comparison import reference_comparisons
    from hilqual.qualify.features import evaluate_features
    from hilqual.suite.results import clean
    from hilqual.tracefile import read_trace_file

    def trace_of(experiment_id: str):
        entry = next((e for e in document["experiments"] if e["id"] == experiment_id), None)
        path = run_dir / entry["trace"] if entry and entry.get("trace") else None
        return read_trace_file(path) if path is not None and path.is_file() else None

    features = evaluate_features(document["experiments"])
    health = {e["id"]: e for e in document["experiments"]}
    for record in features:  # a feature read off an unhealthy run is an error, as a criterion
        exp = health.get(record["experiment"])
        if exp and not exp.get("expected_unfit") and exp["health"]["verdict"] != "pass":
            record["verdict"], record["note"] = "error", exp["health"]["reason"]
    document["reference_features"] = clean(features)
    document["reference_comparisons"] = clean(reference_comparisons(document["experiments"], trace_of))
    if document["reference_features"]:
        document["citations"] += [e for e in citations.entries(["DeereBackhoe2005"])
                                  if e not in document["citations"]]


def rig_parameters(rig) -> list[dict]:
    from hilqual.rig.params import RIG_SCHEMA

    return [{"key": f"{section}.{key}", "value": rig.values[section][key], "unit": spec.unit,
             "text": rig.texts[f"{section}.{key}"], "source": rig.sources[f"{section}.{key}"],
             "fitted_to": list(rig.fitted_to.get(f"{section}.{key}", ()))}
            for section, specs in RIG_SCHEMA.items() for key, spec in specs.items()]
