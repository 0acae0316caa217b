"""``identify.html``: the page of an identification folder, in the report's style.

Reads ``summary.json`` (or takes it from the run that just wrote it); draws the convergence
and identifiability plots inline as SVG ``data:`` URIs (nothing fetched, an SVG in an
``<img>`` runs no script); every text goes through jinja2's autoescaping.  The template is
``hilqual/identify/templates/identify.html.j2``; it includes the report's own style sheet.
"""

from __future__ import annotations

import json
from pathlib import Path


from hilqual.errors import InputError
from hilqual.identify.plots import convergence_svg, identifiability_svg
from hilqual.qualify.text import expected_text, format_value
from hilqual.report.html import svg_data_uri, template

__all__ = ["render_identify_html", "IDENTIFY_REPORT_NAME"]

IDENTIFY_REPORT_NAME = "identify.html"


def _measured(value) -> str:
    if isinstance(value, list):
        return ", ".join(format_value(v) for v in value)
    return format_value(value)


def _unit(metric: str) -> str:
    from hilqual.units import metric_unit

    try:
        return metric_unit(metric)
    except ValueError:
        return ""


def _rate(entry: dict) -> str:
    if not entry or not entry.get("total"):
        return "—"
    return f"{entry['pass']}/{entry['total']}"


def _content(summary: dict, folder: Path) -> dict:
    convergence = []
    path = folder / "convergence.csv"
    if path.is_file():
        import csv

        with open(path, encoding="utf-8") as handle:
            convergence = [{"n": int(r["n"]), "objective": float(r["objective"]),
                            "best": float(r["best"]), "batch": r["batch"]}
                           for r in csv.DictReader(handle)]
    ident = summary["identifiability"]
    images = []
    if convergence:
        svg = convergence_svg(convergence)
        images.append({"name": "convergence", "svg": svg, "uri": svg_data_uri(svg),
                       "caption": "Objective of each evaluation in the order asked (dots) and "
                                  "the best so far (line); 0 is drawn at 1e-3."})
    svg = identifiability_svg(ident["parameters"], ident["standard_error"], ident["threshold"],
                              ident["correlation"])
    images.append({"name": "identifiability", "svg": svg, "uri": svg_data_uri(svg),
        "caption": "Left: standard error of each parameter as a share of its searched range "
                   "(green: determined). Right: correlations at the optimum."})
    for image in images:
        (folder / "plots").mkdir(exist_ok=True)
        (folder / "plots" / f"{image.pop('name')}.svg").write_bytes(image.pop("svg"))
    rows = []
    for r in summary["verdicts"]["rows"]:
        unit = _unit(r["metric"])
        rows.append({**r, "expected_text": expected_text(r["expected"], unit),
                     "before": {**r["before"], "measured_s": _measured(r["before"].get("measured"))},
                     "after": {**r["after"], "measured_s": _measured(r["after"].get("measured"))}})
    rates = {role: {k: _rate(v) for k, v in entry.items()}
             for role, entry in summary["verdicts"]["pass_rate"].items()}
    band_rates = {role: {k: _rate(v) for k, v in entry.items()}
                  for role, entry in summary["verdicts"]["band_pass_rate"].items()}
    parameters = [{**p, "identified_s": format_value(p["identified"]),
                   "prior_s": format_value(p["prior"]),
                   "interval_s": f"{format_value(p['interval'][0])} … {format_value(p['interval'][1])}",
                   "searched_s": f"{format_value(p['searched'][0])} … {format_value(p['searched'][1])}",
                   "sigma_s": format_value(p["standard_error_z"]),
                   "ratio_s": format_value(p.get("ratio_to_prior"))}
                  for p in summary["parameters"]]
    names = ident["parameters"]
    correlation = [[("—" if v is None else f"{v:+.2f}") for v in row]
                   for row in ident["correlation"]]
    weakest = sorted(zip(names, ident["weakest_direction"]), key=lambda t: -abs(t[1]))[:3]
    return {"s": summary, "images": images, "rows": rows, "rates": rates, "band_rates": band_rates,
            "parameters": parameters, "names": names, "correlation": correlation,
            "weakest": [(n, f"{w:+.2f}") for n, w in weakest],
            "objective_prior": format_value(summary["objective"]["prior"]),
            "objective_best": format_value(summary["objective"]["best"])}


def render_identify_html(folder: str | Path, summary: dict | None = None) -> Path:
    """Write ``<folder>/identify.html`` and return its path.

    Raises
    ------
    InputError
        No folder or no readable summary.json.
    """
    folder = Path(folder)
    if summary is None:
        try:
            summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(f"no identification summary: {exc}", file=str(folder)) from None
    html = template("identify.html.j2").render(**_content(summary, folder))
    path = folder / IDENTIFY_REPORT_NAME
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(html, encoding="utf-8")
    tmp.replace(path)
    return path
