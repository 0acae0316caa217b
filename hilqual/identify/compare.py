"""Training and held-out verdicts of the rig before and after identification, as the suite sees them.

Both rigs run through the suite's own path (:func:`hilqual.suite.runner.plan_tasks`,
:func:`~hilqual.suite.execute.execute`: a study on :func:`hilqual.suite.study.run_study`,
:func:`~hilqual.suite.verdicts.evaluate_experiments`):
the rig file before, and the identified file after, each with the controller tables calibrated
on it -- exactly what ``hilqual run-suite --rig <file>`` would report for these figures, at
the held-out seeds (default 0, 1, 2; a criterion passes only at every seed).  Identified
environment values are passed to the experiments that read them as experiment overrides.

Besides the suite's verdicts each row carries the *band verdict*: the criterion's band on its
measured values with the runs' health set aside (what the objective scores,
:mod:`hilqual.identify.objective`).  Where every run of an experiment fails H1 -- the twin's
pressure loop does on this rig, whatever its uncertain values -- the suite's verdicts are all
errors before and after, and only the band verdicts show whether the identified values moved
the held-out metrics into their bands.  They are labelled as such, never counted as passes.

Each row is a criterion with its *role*: ``training`` (its figure trained), ``held_out``, or
``other`` (a figure of a run experiment that is neither); H1 rows are ``training`` when H1
trains (for the training experiments), ``held_out`` when it is held out, else ``other``.
"""

from __future__ import annotations

from typing import Mapping, Sequence

from hilqual.identify.objective import HEALTH_FIGURE

__all__ = ["suite_outcomes", "verdict_rows", "pass_rate", "side_by_side"]


def suite_outcomes(experiments, figures, rig_path: str,
                   environment_values: Mapping[str, Mapping[str, object]], seeds: Sequence[int],
                   jobs: int = 1, scheduler: str | None = None):
    """Outcomes of ``experiments`` on the rig file ``rig_path`` (the suite's run path): the
    suite's, and those of the same runs with their health set aside (band verdicts)."""
    import dataclasses

    from hilqual.identify.parameters import environment_overrides
    from hilqual.adapters import make_adapter
    from hilqual.suite.execute import execute
    from hilqual.suite.runner import plan_tasks
    from hilqual.suite.verdicts import evaluate_experiments

    tasks = []
    for experiment in experiments:
        tasks += plan_tasks([experiment], rig_path=rig_path, rig_overrides={},
                            experiment_overrides=environment_overrides(experiment,
                                                                       environment_values),
                            seeds=tuple(seeds), traces_dir=None, figures=figures,
                            quiet=True)  # the twin: one quiet re-run per point for H1
    results = execute(tasks, preparing=make_adapter(rig_path).preparing, jobs=jobs,
                      scheduler=scheduler)[0]
    bare = [dataclasses.replace(r, health=None) for r in results]
    return (evaluate_experiments(experiments, results, figures, seeds=tuple(seeds)),
            evaluate_experiments(experiments, bare, figures, seeds=tuple(seeds)))


def _role(figure: str, experiment_id: str, training: set, held_out: set,
          training_experiments: set) -> str:
    if figure == HEALTH_FIGURE:
        if HEALTH_FIGURE in training and experiment_id in training_experiments:
            return "training"
        return "held_out" if HEALTH_FIGURE in held_out else "other"
    if figure in training:
        return "training"
    return "held_out" if figure in held_out else "other"


def verdict_rows(outcomes, training: Sequence[str], held_out: Sequence[str],
                 training_experiments: Sequence[str], bands=None) -> list[dict]:
    """One row per criterion (and one H1 row per experiment) of the outcomes; ``bands`` (the
    outcomes with health set aside) adds each criterion's ``band_verdict``."""
    training, held_out = set(training), set(held_out)
    trained = set(training_experiments)
    band_of = {o.experiment.id: o for o in bands or ()}
    rows = []
    for outcome in outcomes:
        exp = outcome.experiment
        count: dict[tuple, int] = {}
        plain = band_of.get(exp.id)
        for i, c in enumerate(outcome.criteria):
            v = c.verdict
            ident = (exp.id, v.figure, v.metric)
            count[ident] = count.get(ident, 0) + 1
            rows.append({"experiment": exp.id, "figure": v.figure, "metric": v.metric,
                         "n": count[ident], "role": _role(v.figure, exp.id, training, held_out,
                                                          trained),
                         "expected": v.expected, "measured": v.measured, "verdict": v.verdict,
                         "passed_seeds": c.passed_seeds, "reason": v.reason,
                         "band_verdict": plain.criteria[i].verdict.verdict if plain else None,
                         "band_passed_seeds": plain.criteria[i].passed_seeds if plain else None,
                         "seeds": [{"seed": s, "measured": sv.measured, "verdict": sv.verdict}
                                   for s, sv in c.seeds]})
        h = outcome.health
        if h is not None:
            healthy = sum(v == "pass" for _, _, v in h.runs)
            rows.append({"experiment": exp.id, "figure": HEALTH_FIGURE,
                         "metric": "whole_record_health", "n": 1,
                         "role": _role(HEALTH_FIGURE, exp.id, training, held_out, trained),
                         "expected": {"health": "all hold"}, "measured": None,
                         "verdict": h.verdict, "passed_seeds": f"{healthy}/{len(h.runs)}",
                         "reason": h.reason, "band_verdict": h.verdict,
                         "band_passed_seeds": f"{healthy}/{len(h.runs)}", "seeds": []})
    return rows


def pass_rate(rows: Sequence[dict], role: str, field: str = "verdict") -> dict:
    """{pass, fail, error, total, rate} of the rows of one role (a row passes at every seed);
    ``field = "band_verdict"`` counts the band verdicts (health set aside)."""
    chosen = [r for r in rows if r["role"] == role]
    counts = {k: sum(r[field] == k for r in chosen) for k in ("pass", "fail", "error")}
    total = len(chosen)
    return {**counts, "total": total, "rate": counts["pass"] / total if total else None}


_FIELDS = ("measured", "verdict", "passed_seeds", "reason", "band_verdict", "band_passed_seeds")


def side_by_side(before: Sequence[dict], after: Sequence[dict]) -> list[dict]:
    """Rows matched by (experiment, figure, metric, n): before and after in one row."""
    index = {(r["experiment"], r["figure"], r["metric"], r["n"]): r for r in after}
    out = []
    for row in before:
        key = (row["experiment"], row["figure"], row["metric"], row["n"])
        other = index.get(key, {})
        out.append({"experiment": row["experiment"], "figure": row["figure"],
                    "metric": row["metric"], "role": row["role"], "expected": row["expected"],
                    "before": {k: row.get(k) for k in _FIELDS},
                    "after": {k: other.get(k) for k in _FIELDS}})
    return out
