"""``sweep.html``: the report of a sweep folder (``hilqual sweep``).

Reads ``summary.json`` and the plots ``hilqual.sweep.plots`` saved in ``plots/``; writes one
self-contained HTML file next to them: what was swept and how, the distribution of every
metric, the probability of passing every criterion with its confidence interval (per grid
point too), the sensitivity ranking, and the three plots inline as SVG.  Same page style,
escaping and content-security policy as ``report.html`` (:mod:`hilqual.report.html`).
"""

from __future__ import annotations

from pathlib import Path

from hilqual import __version__
from hilqual.errors import InputError
from hilqual.qualify.text import expected_text, format_value
from hilqual.report.html import svg_data_uri, write_page
from hilqual.report.run import read_document

__all__ = ["render_sweep_html", "SWEEP_REPORT_NAME"]

SWEEP_REPORT_NAME = "sweep.html"
_PLOTS = (("metrics", "Distribution of each metric over the samples; criteria bands shaded."),
          ("pass_probability", ("Probability of passing each criterion, with its 95 % "
                                "Clopper-Pearson interval.")),
          ("sensitivity", "Spearman rank correlation of each parameter with each metric."))
_STATS = ("mean", "std", "min", "p05", "p50", "p95", "max")


def _load_summary(folder: Path) -> dict:
    summary = read_document(folder, "summary.json", folder_kind="sweep", how="run hilqual sweep first")
    for key in ("metrics", "criteria", "parameters", "samples"):
        if key not in summary:
            raise InputError(f"summary.json has no '{key}'", file=str(folder / "summary.json"),
                             key=key)
    return summary


def _distribution_text(distribution: dict) -> str:
    d = dict(distribution)
    kind, unit = d.pop("dist", "?"), d.pop("unit", "")
    body = ", ".join(f"{k} = {format_value(v)}" for k, v in d.items() if v is not None)
    return f"{kind}({body})" + (f" [{unit}]" if unit and unit != "dimensionless" else "")


def _probability_text(entry: dict) -> str:
    p, ci = entry.get("probability"), entry.get("ci") or [None, None]
    if p is None:
        return "—"
    return f"{p:.3f} [{ci[0]:.3f}, {ci[1]:.3f}]"


def _content(summary: dict, folder: Path) -> dict:
    metrics = [{"name": name, "unit": m.get("unit", ""), "n": m.get("n", 0),
                "missing": m.get("missing", 0),
                "stats": [format_value(m.get(k)) for k in _STATS]}
               for name, m in summary["metrics"].items()]
    units = {name: m.get("unit", "") for name, m in summary["metrics"].items()}
    criteria = []
    for c in summary["criteria"]:
        unit = units.get(c.get("metric", ""), "")
        criteria.append({
            "name": c.get("name", ""), "figure": c.get("figure") or "", "kind": c.get("kind", ""),
            "expected": expected_text(c.get("expected"), unit),
            "counts": f"{c.get('pass', 0)} / {c.get('fail', 0)} / {c.get('error', 0)}",
            "probability": _probability_text(c),
            "by_grid": [{"grid_point": g.get("grid_point"), "probability": _probability_text(g)}
                        for g in c.get("by_grid_point", [])]})
    sensitivity = []
    for metric, ranking in (summary.get("sensitivity") or {}).items():
        top = [r for r in ranking if r.get("spearman_rho") is not None][:3]
        sensitivity.append({"metric": metric, "ranking": [
            {"parameter": r["parameter"], "rho": f"{r['spearman_rho']:+.2f}",
             "p": format_value(r.get("p_value"))} for r in top]})
    parameters = [{"name": k, "distribution": _distribution_text(v.get("distribution", {})),
                   "random": "random" if v.get("random") else "grid"}
                  for k, v in summary["parameters"].items()]
    images = []
    for name, caption in _PLOTS:
        svg = folder / "plots" / f"{name}.svg"
        if svg.is_file():
            images.append({"name": name, "caption": caption, "uri": svg_data_uri(svg.read_bytes())})
    samples = summary["samples"]
    return {"title": str(summary.get("title") or ""), "experiment": str(summary.get("experiment", "")),
            "spec": str(summary.get("spec", "")), "seed": summary.get("seed"),
            "samples": samples, "tables": str(summary.get("tables", "")),
            "method": str(summary.get("sensitivity_method", "")), "version": __version__,
            "parameters": parameters, "metrics": metrics, "criteria": criteria,
            "sensitivity": sensitivity, "images": images, "stats": _STATS,
            "missing_plots": [n for n, _ in _PLOTS if n not in {i["name"] for i in images}]}


def render_sweep_html(folder: str | Path, summary: dict | None = None) -> Path:
    """Write ``<folder>/sweep.html`` from its ``summary.json`` and ``plots/``; return the path.

    ``summary`` is the summary document when the caller has it already (the sweep that just
    wrote it); otherwise it is read from the folder.

    Raises
    ------
    hilqual.errors.InputError
        No folder, no or invalid summary.json.
    """
    folder = Path(folder)
    content = _content(_load_summary(folder) if summary is None else summary, folder)
    return write_page("sweep.html.j2", folder / SWEEP_REPORT_NAME, s=content)
