"""Approved verdicts: what the project's own CI holds every run to.

The gate may fail honestly (a requirement the twin does not meet stays failed); what must not
happen unnoticed is a *change*.  ``hilqual approve RUN_DIR`` writes the verdict of every
criterion and H1 of a full run, at each of its seeds, and its metric values into
``reference_data/approved/<rig name>.json`` -- one line per verdict, so the diff of an approval
is read in the commit that makes it.  ``hilqual approve RUN_DIR --check`` compares a run with
that file and exits 1 when any verdict differs in either direction (an unexpected pass must be
approved too), when a metric regressed against the approved value (the figures' regression
rules), or when the file belongs to another catalogue, rig file or set of seeds.
"""

from __future__ import annotations

import json
from pathlib import Path

from hilqual.errors import InputError
from hilqual.fileio import read_json, write_atomic
from hilqual.results import Results, load_results
from hilqual.qualify.criteria import check_regression
from hilqual.qualify.figures import load_figures
from hilqual.paths import APPROVED_DIR

__all__ = ["APPROVED_DIR", "approved_path", "approved_document", "write_approved",
           "check_approved", "read_run", "read_approved", "compare_with_approved",
           "verdict_keys", "metric_values"]


def approved_path(rig_name: str, directory: Path | None = None) -> Path:
    return Path(directory or APPROVED_DIR) / f"{rig_name}.json"


def read_approved(path: Path) -> dict:
    """The approved verdicts at ``path``, or an InputError naming the file."""
    if not path.is_file():
        raise InputError("no approved verdicts for this rig: approve a full run first "
                         "(hilqual approve RUN_DIR)", file=str(path))
    try:
        return read_json(path)
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read the approved verdicts: {exc}", file=str(path)) from None


def compare_with_approved(results: Results, directory: Path | None = None
                          ) -> tuple[Path, dict, list[str]]:
    """(approved file, its document, every difference of the run from it: empty when the run
    matches) -- what ``hilqual approve RUN_DIR --check`` prints.  InputError when the rig
    has no approved file or it cannot be read."""
    path = approved_path(results.rig.name, directory)
    approved = read_approved(path)
    figures = results.catalogue.figures
    return path, approved, check_approved(results, approved, Path(figures) if figures else None)


def read_run(run_dir: Path) -> Results:
    """A run folder's results (results.json of schema 3, or 2), or an InputError naming the
    file."""
    return load_results(Path(run_dir) / "results.json")


def verdict_keys(results: Results) -> dict[str, str]:
    """'<experiment> :: <figure> <metric> #n' -> 'pass fail pass' (one verdict per seed)."""
    out = {}
    for exp in results.experiments:
        seen: dict[tuple, int] = {}
        for c in exp.criteria:
            n = seen.setdefault((c.figure, c.metric), 0)
            seen[(c.figure, c.metric)] += 1
            out[f"{exp.id} :: {c.figure} {c.metric} #{n}"] = " ".join(s.verdict for s in c.seeds)
        runs = sorted(exp.health.seeds, key=lambda r: (r.seed, r.point))
        out[f"{exp.id} :: H1 whole_record_health"] = " ".join(r.verdict for r in runs)
    return out


def metric_values(results: Results) -> dict[str, float | None]:
    """``'<experiment> | <point> | <seed> | <metric>'`` -> the value of a run (None: not
    computed)."""
    out = {}
    for exp in results.experiments:
        for name, entry in exp.metrics.items():
            for seed, value in zip(results.seeds, entry.per_seed):
                for point, v in enumerate(value if isinstance(value, list) else [value]):
                    out[f"{exp.id} | {point} | {seed} | {name}"] = None if v is None else float(v)
    return out


def _metric_keys(results: Results) -> dict[str, float | None]:
    # 6 significant digits: far below every regression tolerance, and a change that small
    # does not show in an approval's diff
    return {key: None if v is None else float(f"{v:.6g}")
            for key, v in metric_values(results).items()}


def approved_document(results: Results, traces: dict | None = None) -> dict:
    """The approved-verdicts file of a full run; ``traces``: the approved traces written
    beside it (:func:`hilqual.baselines.approved.write_approved_traces`), by name."""
    if results.catalogue.partial:
        raise InputError("a partial run (-k or ids) cannot be approved: approve a full run",
                         key="RUN_DIR")
    if results.rig.overrides:
        raise InputError("a run with --set rig overrides cannot be approved", key="RUN_DIR")
    return {"schema": 1, "run_id": results.run_id, "started_at": results.started_at,
            "hilqual_version": results.hilqual_version,
            "catalogue_sha256": results.catalogue.sha256,
            "rig": {"name": results.rig.name, "file_sha256": results.rig.file_sha256},
            "seeds": list(results.seeds), "gate": results.gate.verdict,
            "verdicts": verdict_keys(results), "metrics": _metric_keys(results),
            "traces": dict(traces or {})}


def write_approved(results: Results, path: Path,
                   traces: dict | None = None) -> tuple[Path, list[str]]:
    """Write the approved file; return it and the verdicts that changed from the previous one."""
    new = approved_document(results, traces)
    changed = []
    if path.is_file():
        try:
            old = json.loads(path.read_text(encoding="utf-8")).get("verdicts", {})
        except (OSError, json.JSONDecodeError):
            old = {}
        for key in sorted(set(old) | set(new["verdicts"])):
            if old.get(key) != new["verdicts"].get(key):
                changed.append(f"{key}: {old.get(key, '(none)')} -> {new['verdicts'].get(key, '(none)')}")
    write_atomic(path, json.dumps(new, indent=1, sort_keys=True, ensure_ascii=False) + "\n")
    return path, changed


def _rule(figures, figure: str, metric: str):
    try:
        checks = figures[figure].checks_for(metric)
    except KeyError:
        return None
    return checks[0].regression if checks else None


def check_approved(results: Results, approved: dict,
                   figures_file: Path | None = None) -> list[str]:
    """Every difference of a run from the approved file (empty: the run matches)."""
    problems = []
    for what, run_value, ok_value in (
            ("catalogue contents", results.catalogue.sha256, approved["catalogue_sha256"]),
            ("rig file", results.rig.file_sha256, approved["rig"]["file_sha256"]),
            ("seeds", list(results.seeds), approved["seeds"])):
        if run_value != ok_value:
            problems.append(f"the approved verdicts are for other {what} ({ok_value} here "
                            f"{run_value}): re-approve with `hilqual approve RUN_DIR`")
    if problems:
        return problems
    run_verdicts, ok_verdicts = verdict_keys(results), approved["verdicts"]
    for key in sorted(set(run_verdicts) | set(ok_verdicts)):
        if run_verdicts.get(key) != ok_verdicts.get(key):
            problems.append(f"verdict changed: {key}: approved {ok_verdicts.get(key, '(none)')}, "
                            f"now {run_verdicts.get(key, '(none)')}")
    figures = load_figures(figures_file)
    rules = {(exp.id, c.metric): _rule(figures, c.figure, c.metric)
             for exp in results.experiments for c in exp.criteria}
    ok_metrics = approved["metrics"]
    for key, value in _metric_keys(results).items():
        exp_id, _, _, metric = [p.strip() for p in key.split("|")]
        rule = rules.get((exp_id, metric))
        if rule is None or key not in ok_metrics:
            continue
        baseline = ok_metrics[key]
        result = check_regression(float("nan") if value is None else value,
                                  None if baseline is None else float(baseline),
                                  tolerance=rule.tolerance, direction=rule.direction,
                                  absolute=rule.absolute)
        if result.regressed:
            problems.append(f"regressed against the approved run: {key}: {result.reason}")
    return problems
