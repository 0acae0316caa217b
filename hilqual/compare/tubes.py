"""``hilqual compare``'s trace tubes: each later run's traces against the first run's, in the
tubes the gate draws against the approved run (:mod:`hilqual.baselines.compare`).

The first run is the reference: its experiment's recorded ``trace_baseline`` (the signals and
tolerances of that run; the defaults for a run that recorded none) says what is compared and
how closely.  Traces of any two runs are compared (another seed or rig, unlike the gate, which
compares like with like only).  The rows and plots are those of the report
(:mod:`hilqual.report.tubes`).
"""

from __future__ import annotations

from pathlib import Path

from hilqual.baselines.compare import compare_trace
from hilqual.baselines.tolerances import BaselineSpec, default_spec
from hilqual.report.tubes import MAX_TUBE_PLOTS, tube_plot

__all__ = ["experiment_tubes"]


def _spec(exp) -> BaselineSpec:
    recorded = exp.trace_baseline
    if recorded is not None and recorded.get("signals") is not None:
        return BaselineSpec.from_dict(recorded)
    return default_spec()


def _traces(column, exp_id: str) -> dict:
    exp = column.experiment(exp_id)
    if exp is None:
        return {}
    return {Path(n).stem: column.run.run_dir / n for n in exp.traces if n}


def experiment_tubes(exp_id: str, runs) -> dict:
    """``{"rows": [...], "plots": [...]}``: every later run's traces of ``exp_id`` against the
    first run's (rows: run label, trace, signal, status, reason)."""
    first = runs[0].experiment(exp_id)
    rows, plots = [], []
    if first is None:
        return {"rows": rows, "plots": plots}
    spec, reference = _spec(first), _traces(runs[0], exp_id)
    for column in runs[1:]:
        for name, path in _traces(column, exp_id).items():
            if name not in reference or not path.is_file():
                continue
            entries = compare_trace(path, reference[name], spec, name=name, like=False)
            rows += [{"run": column.label, **e} for e in entries]
            moved = [e for e in entries if e["status"] in ("pass", "fail")
                     and not e.get("identical")]
            if moved and len(plots) < MAX_TUBE_PLOTS:
                plot = tube_plot(exp_id, name, path, moved)
                plot.key = f"cmp-{column.color}-{plot.key}"
                plots.append(plot)
    return {"rows": rows, "plots": plots}
