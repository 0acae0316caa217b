"""Which parameters the training figures determine: sensitivities at the optimum.

The objective is zero anywhere inside every band, so its own Hessian says little; the
training *metrics* keep moving inside the bands.  At the identified point ``z*`` (unit cube of
the declared scales) each training criterion's readings become residuals in band widths,
``r = (x − offset) / width`` (:func:`hilqual.identify.objective.reading`), and

- ``J`` = ∂r/∂z by central differences with step ``h`` (one-sided at a bound), 2 evaluations
  per parameter, run like any other evaluation (through the executor, into the store);
- ``H = JᵀJ``, the Gauss–Newton Hessian of ½‖r‖²: the curvature of the fit in the
  directions of the parameters;
- ``C = (H + I/σ₀²)⁻¹`` with ``σ₀ = 1/√12``: the declared range is the prior, with the spread
  of a uniform distribution over it (a linearisation knows no bounds; without it, one metric
  and two parameters would let either move "anywhere", far outside its range, to make up for
  the other); the standard error ``σᵢ = √Cᵢᵢ`` -- how far ``zᵢ`` may move, the others
  following, before the training metrics move by about one band width -- is at most σ₀ ≈ 0.29,
  reached when the figures say nothing; the correlations are ``Cᵢⱼ / (σᵢ σⱼ)``;
- a parameter is **determined** when ``σᵢ`` is below ``determined_below`` (default 0.1 of its
  range: the figures narrow it about three-fold or more); otherwise the training figures
  cannot tell its value, and the report says so.  The weakest eigenvector of ``H`` names the
  combination they see least (e.g. hose volume against bulk modulus: only their ratio shapes
  the pressure dynamics).

This is local (linear at ``z*``) identifiability; a criterion whose metric moves in steps
(a settling time on the 1 ms grid) is seen only when the step ``h`` moves it.  A reading
that *jumps* across the difference instead (its slopes below and above ``z*`` differ by more
than a factor 3 or in sign: a fit that changed its local minimum, a stick-slip event that moved)
is no evidence of a parameter: that entry of ``J`` is set to 0 and listed in ``nonsmooth``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["difference_points", "residuals", "Identifiability", "analyse", "PRIOR_SIGMA"]

#: spread of the prior: a uniform distribution over the range, 1/√12 of it [share of the range]
PRIOR_SIGMA = 12.0 ** -0.5


def difference_points(z_best: Sequence[float], step: float) -> list[tuple[list[float], list[float]]]:
    """Per parameter, the (plus, minus) points of its central difference, inside [0, 1]."""
    points = []
    for i in range(len(z_best)):
        plus, minus = list(z_best), list(z_best)
        plus[i], minus[i] = min(z_best[i] + step, 1.0), max(z_best[i] - step, 0.0)
        points.append((plus, minus))
    return points


def residuals(terms: Sequence[dict], widths: dict[str, list[float]]) -> dict[tuple, float]:
    """(term name, seed index, point index) → residual in band widths; NaN when not measured.

    ``widths`` (term name → per-seed width) fixes the scale at the optimum, so the residuals
    of the difference points share it.
    """
    out: dict[tuple, float] = {}
    for term in terms:
        for s, values in enumerate(term["readings"]):
            width = widths.get(term["name"], term["widths"])[s]
            if values is None:
                out[(term["name"], s, 0)] = math.nan
                continue
            for k, value in enumerate(values):
                out[(term["name"], s, k)] = (value - term["offsets"][s]) / width
    return out


@dataclass
class Identifiability:
    """The local identifiability at the optimum (see the module docstring)."""

    parameters: list[str]
    step: float
    jacobian_rows: list[str]
    jacobian: list[list[float]]
    hessian: list[list[float]]
    sensitivity: list[float]
    standard_error: list[float]
    correlation: list[list[float | None]]
    determined: list[bool]
    eigenvalues: list[float]
    weakest_direction: list[float]
    threshold: float
    #: (reading / parameter) pairs whose sensitivity was a jump, not a slope (set to 0)
    nonsmooth: list[str]

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def _finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _jumps(minus: float, centre: float, plus: float, below: float, above: float) -> bool:
    """Whether a reading jumps rather than slopes across a central difference: its one-sided
    slopes differ by more than a factor 3 or in sign (a smooth reading's agree to within the
    step's curvature).  A one-sided difference (at a bound) cannot tell: False."""
    if below <= 0.0 or above <= 0.0 or not all(map(math.isfinite, (minus, centre, plus))):
        return False
    back, forward = (centre - minus) / below, (plus - centre) / above
    return abs(forward - back) > 0.5 * (abs(forward) + abs(back))


def analyse(names: Sequence[str], z_best: Sequence[float], best_terms: Sequence[dict],
            pairs: Sequence[tuple[Sequence[dict], Sequence[dict]]], *, step: float,
            threshold: float) -> Identifiability:
    """Jacobian, Hessian, standard errors and correlations from the evaluated points.

    ``pairs[i]`` are the terms of the (plus, minus) points of :func:`difference_points`.
    """
    widths = {t["name"]: t["widths"] for t in best_terms}
    centre = residuals(best_terms, widths)
    rows = sorted(centre)
    columns, nonsmooth = [], []
    for i, (plus, minus) in enumerate(pairs):
        r_plus, r_minus = residuals(plus, widths), residuals(minus, widths)
        hi, lo = min(z_best[i] + step, 1.0), max(z_best[i] - step, 0.0)
        column = []
        for k in rows:
            slope = (r_plus.get(k, math.nan) - r_minus.get(k, math.nan)) / (hi - lo)
            if _jumps(r_minus.get(k, math.nan), centre[k], r_plus.get(k, math.nan), z_best[i] - lo, hi - z_best[i]):
                slope = 0.0
                nonsmooth.append(f"{k[0]} seed#{k[1]} point#{k[2]} / {names[i]}")
            column.append(slope)
        columns.append(column)
    jacobian = np.array(columns, dtype=float).T.reshape(len(rows), len(names))
    keep = np.isfinite(jacobian).all(axis=1)
    j = jacobian[keep]
    hessian = j.T @ j
    eigenvalues, vectors = np.linalg.eigh(hessian)
    inverse = np.linalg.inv(hessian + np.eye(len(names)) / PRIOR_SIGMA**2)
    sigma = np.sqrt(np.clip(np.diag(inverse), 0.0, None))
    correlation = [[_finite_or_none(inverse[a, b] / (sigma[a] * sigma[b]))
                    for b in range(len(names))] for a in range(len(names))]
    return Identifiability(
        parameters=list(names), step=step,
        jacobian_rows=[f"{name} seed#{s} point#{k}" for (name, s, k), ok in zip(rows, keep) if ok],
        jacobian=j.tolist(), hessian=hessian.tolist(),
        sensitivity=np.sqrt(np.diag(hessian)).tolist(), standard_error=sigma.tolist(),
        correlation=correlation, determined=[bool(s <= threshold) for s in sigma],
        eigenvalues=eigenvalues.tolist(), weakest_direction=vectors[:, 0].tolist(),
        threshold=threshold, nonsmooth=nonsmooth)
