"""The folder of an identification (``reports/identify-<id>/``).

- ``<rig>-identified.toml``: the identified rig file (:mod:`hilqual.identify.rigfile`); it
  loads with the rig-file loader and ``hilqual run-suite --rig`` runs the suite on it;
- ``<environment>-identified.toml``: the same for each environment file with identified
  values (the suite reads environments from ``reference_data/environments/``: apply them with
  ``--set environment.<key>=...``, as :mod:`hilqual.identify.compare` does);
- ``convergence.csv``: every evaluation the search asked for, in order, with the best so far;
- ``summary.json``: the spec, every parameter (declared and searched range, prior, identified
  value, standard error, determined or not), the search, the objective's terms at the prior and
  at the optimum, the identifiability (Jacobian, Gauss–Newton Hessian, correlations), and the
  training and held-out verdicts before and after side by side with their pass rates;
- ``plots/*.svg`` and ``identify.html`` (:mod:`hilqual.identify.report`);
- ``evaluations.sqlite``: every evaluation (:mod:`hilqual.identify.store`).
"""

from __future__ import annotations

import csv
import io
import json
import math
import statistics
from pathlib import Path

from hilqual import __version__
from hilqual.identify.evaluate import vector_key
from hilqual.identify.compare import pass_rate, side_by_side, suite_outcomes, verdict_rows
from hilqual.identify.parameters import environment_files, split_overrides
from hilqual.identify.rigfile import (identified_text, rounded_values, write_identified_environment,
                                      write_identified_rig)

__all__ = ["write_outputs", "SUMMARY_NAME", "CONVERGENCE_NAME"]

SUMMARY_NAME = "summary.json"
#: within this share of the range from an end, an identified value is "at a bound"
_AT_BOUND = 0.01
CONVERGENCE_NAME = "convergence.csv"


def _atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def _clean(value):
    """JSON-safe: NaN/inf → None, recursively."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    return value


def _convergence(history: list[dict]) -> list[dict]:
    rows, best = [], math.inf
    for h in history:
        best = min(best, h["objective"])
        rows.append({"n": len(rows) + 1, "batch": h["batch"], "objective": h["objective"],
                     "best": best})
    return rows


def _write_convergence(path: Path, rows: list[dict]) -> None:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=["n", "batch", "objective", "best"],
                            lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    _atomic(path, buffer.getvalue())


def _generations(rows: list[dict]) -> list[dict]:
    by: dict[str, list[float]] = {}
    for r in rows:
        by.setdefault(r["batch"], []).append(r["objective"])
    return [{"batch": k, "best": min(v), "median": statistics.median(v), "n": len(v)}
            for k, v in by.items()]


def _parameter_rows(prepared, values, identifiability) -> list[dict]:
    rows = []
    for i, (p, value) in enumerate(zip(prepared.parameters, values)):
        sigma = identifiability.standard_error[i]
        z = p.to_unit(value)
        low, high = p.from_unit(max(z - sigma, 0.0)), p.from_unit(min(z + sigma, 1.0))
        rows.append({
            "key": p.key, "target": p.target, "unit": p.unit or "dimensionless",
            "scale": p.scale, "declared": p.declared.as_written(),
            "searched": [p.low / p.per_unit, p.high / p.per_unit],
            "prior": p.prior / p.per_unit, "identified": value / p.per_unit,
            "identified_text": identified_text(p, value), "z": z,
            "ratio_to_prior": value / p.prior if p.prior else None,
            "standard_error_z": sigma, "interval": [low / p.per_unit, high / p.per_unit],
            "determined": identifiability.determined[i],
            # a value at an end of its range: the range (or the model) does not hold the fit
            "at_bound": z <= _AT_BOUND or z >= 1.0 - _AT_BOUND,
            "sensitivity": identifiability.sensitivity[i]})
    return rows


def _terms(evaluation) -> list[dict]:
    return [{"name": t["name"], "figure": t["figure"], "metric": t["metric"],
             "distance": sum(t["distances"]), "verdicts": t["verdicts"],
             "readings": t["readings"]} for t in evaluation.terms]


def _files(prepared, out: Path, values) -> dict:
    spec, parameters = prepared.spec, prepared.parameters
    rig_target = out / f"{prepared.rig_path.stem}-identified.toml"
    write_identified_rig(prepared.rig_path, rig_target, parameters, values,
                         identification=spec.name, training=spec.training)
    files = {"rig": str(rig_target)}
    _, by_file = split_overrides(parameters, values)
    for stem in by_file:
        path = environment_files()[stem][0]
        target = out / f"{stem}-identified.toml"
        write_identified_environment(path, target, parameters, values, stem=stem,
                                     identification=spec.name, training=spec.training)
        files[f"environment.{stem}"] = str(target)
    return files


def _verdicts(prepared, figures, rig_file: str, values, jobs: int, scheduler) -> dict:
    spec = prepared.spec
    experiments = prepared.training_experiments + prepared.held_out_experiments
    _, by_file = split_overrides(prepared.parameters, values)
    trained = [e.id for e in prepared.training_experiments]
    rows = {}
    for name, path, values_by_file in (("before", str(prepared.rig_path), {}),
                                       ("after", rig_file, by_file)):
        full, bare = suite_outcomes(experiments, figures, path, values_by_file,
                                    spec.held_out_seeds, jobs, scheduler)
        rows[name] = verdict_rows(full, spec.training, spec.held_out, trained, bare)
    roles = ("training", "held_out", "other")
    return {"seeds": list(spec.held_out_seeds), "rows": side_by_side(rows["before"], rows["after"]),
            "pass_rate": {role: {k: pass_rate(rows[k], role) for k in rows} for role in roles},
            "band_pass_rate": {role: {k: pass_rate(rows[k], role, "band_verdict") for k in rows}
                               for role in roles}}


def write_outputs(prepared, out: Path, evaluator, search, identifiability, prior, *,
                  jobs: int = 1, scheduler: str | None = None) -> dict:
    """Write the identified files, the verdicts, convergence, summary, plots and HTML."""
    from hilqual.identify.report import render_identify_html
    from hilqual.qualify.figures import load_figures

    spec, parameters = prepared.spec, prepared.parameters
    raw = [p.from_unit(z) for p, z in zip(parameters, search.best_z)]
    values = rounded_values(parameters, raw)
    best = evaluator.evaluations[vector_key(search.best_z)]
    files = _files(prepared, out, values)
    figures = load_figures(prepared.figures_path)
    verdicts = _verdicts(prepared, figures, files["rig"], values, jobs, scheduler)
    convergence = _convergence([h for h in evaluator.history if h["batch"] != "identifiability"])
    _write_convergence(out / CONVERGENCE_NAME, convergence)
    summary = _clean({
        "hilqual_version": __version__, "id": spec.name, "spec": spec.source,
        "title": spec.title, "notes": spec.notes,
        "training": list(spec.training), "held_out": list(spec.held_out),
        "seeds": list(spec.seeds), "held_out_seeds": list(spec.held_out_seeds),
        "rig": str(prepared.rig_path), "figures": str(prepared.figures_path),
        # a held-out figure read off a training experiment's record: a weaker test
        "held_out_on_training_records": sorted({c.figure for e in prepared.training_experiments
                                                for c in e.criteria if c.figure in spec.held_out}),
        "experiments": {"training": [e.id for e in prepared.training_experiments],
                        "held_out": [e.id for e in prepared.held_out_experiments],
                        "evaluated": [e.id for e in prepared.run_set]},
        "fingerprint": prepared.context.fingerprint,
        "parameters": _parameter_rows(prepared, values, identifiability),
        "search": {"optimiser": spec.optimiser, "seed": spec.seed, "budget": spec.budget,
                   "batch": prepared.batch, "generations": search.generations,
                   "evaluations": len(convergence), "stop": search.stop, "notes": search.notes,
                   "computed": evaluator.computed, "reused": evaluator.reused,
                   "by_generation": _generations(convergence)},
        "objective": {"prior": prior.objective, "best": search.best_objective,
                      "unit": "band widths summed over criteria and seeds",
                      "prior_terms": _terms(prior), "best_terms": _terms(best)},
        "identifiability": identifiability.to_dict(),
        "verdicts": verdicts, "files": files,
        "commands": {"suite": f"hilqual run-suite --rig {files['rig']}"},
    })
    (out / "plots").mkdir(parents=True, exist_ok=True)
    _atomic(out / SUMMARY_NAME, json.dumps(summary, indent=1))
    render_identify_html(out, summary)
    return summary
