"""Identifiability at the optimum (known linear answers) and the optimisers (on cheap objectives)."""

from __future__ import annotations

import numpy as np
import pytest

from hilqual.identify.evaluate import Evaluation, vector_key
from hilqual.identify.identifiability import PRIOR_SIGMA, analyse, difference_points
from hilqual.identify.optimise import cma_search, de_search


def _terms(residuals: list[float]) -> list[dict]:
    """Terms whose readings are the residuals themselves (offset 0, width 1)."""
    return [{"name": f"t{k}", "readings": [[r]], "offsets": [0.0], "widths": [1.0]}
            for k, r in enumerate(residuals)]


def _analyse(model, z_best, step=0.05):
    pairs = [(_terms(model(plus)), _terms(model(minus)))
             for plus, minus in difference_points(z_best, step)]
    return analyse(["rig.a.x", "rig.a.y", "rig.a.w"][:len(z_best)], z_best, _terms(model(z_best)),
                   pairs, step=step, threshold=0.1)


def test_a_linear_model_gives_its_own_jacobian_and_hessian():
    a = np.array([[100.0, 0.0], [0.0, 0.0], [30.0, 0.0]])  # the second parameter unseen
    result = _analyse(lambda z: list(a @ np.asarray(z)), [0.5, 0.5])
    np.testing.assert_allclose(result.jacobian, a, atol=1e-9)   # central differences are exact
    np.testing.assert_allclose(result.hessian, a.T @ a, atol=1e-6)
    # seen: 1 / sqrt(100^2 + 30^2 + 12); unseen: the prior's spread 1/sqrt(12)
    np.testing.assert_allclose(result.standard_error,
                               [1 / np.sqrt(10900 + 12), PRIOR_SIGMA], rtol=1e-9)
    assert result.determined == [True, False]
    np.testing.assert_allclose(np.abs(result.weakest_direction), [0.0, 1.0], atol=1e-12)


def test_two_confounded_parameters_correlate_and_are_not_determined():
    """Only z1 - z2 is seen (a hose volume against a bulk modulus): each alone is not
    determined, their correlation is close to +1, the weakest direction is (1, 1)/√2."""
    result = _analyse(lambda z: [50.0 * (z[0] - z[1]), 20.0 * (z[0] - z[1])], [0.4, 0.6])
    assert result.determined == [False, False]
    assert result.correlation[0][1] > 0.99
    np.testing.assert_allclose(np.abs(result.weakest_direction), [2**-0.5, 2**-0.5], rtol=1e-9)


def test_one_sided_differences_at_a_bound():
    points = difference_points([0.0, 1.0, 0.5], 0.1)
    assert points[0] == ([0.1, 1.0, 0.5], [0.0, 1.0, 0.5])
    assert points[1] == ([0.0, 1.0, 0.5], [0.0, 0.9, 0.5])
    result = _analyse(lambda z: [10.0 * z[0] + 5.0 * z[1], 3.0 * z[2]], [0.0, 1.0, 0.5], step=0.1)
    np.testing.assert_allclose(result.jacobian, [[10.0, 5.0, 0.0], [0.0, 0.0, 3.0]], atol=1e-9)


class FakeEvaluator:
    """The BatchEvaluator interface on a cheap objective (no simulation)."""

    def __init__(self, objective):
        self.objective, self.history, self.evaluations = objective, [], {}

    def objectives(self, vectors, label):
        out = []
        for z in vectors:
            z = [float(v) for v in z]
            key = vector_key(z)
            self.evaluations[key] = Evaluation(key, z, {}, objective=self.objective(np.array(z)))
            self.history.append({"n": len(self.history) + 1, "batch": label, "key": key,
                                 "objective": self.evaluations[key].objective})
            out.append(self.evaluations[key].objective)
        return out


def _band_objective(z):
    """Zero inside a small box around (0.3, 0.7, 0.55), band widths outside (like the objective)."""
    centre, half = np.array([0.3, 0.7, 0.55]), 0.01
    return float(np.sum(np.maximum(np.abs(z - centre) - half, 0.0) / (2 * half)))


def test_cma_finds_the_box_and_stops_at_zero():
    evaluator = FakeEvaluator(_band_objective)
    state = np.random.get_state()[1].copy()
    result = cma_search(evaluator, [0.5, 0.5, 0.5], sigma0=0.3, budget=2000, seed=3)
    assert result.best_objective == 0.0 and "ftarget" in result.stop
    np.testing.assert_allclose(result.best_z, [0.3, 0.7, 0.55], atol=0.0100001)  # inside the box
    assert len(evaluator.history) < 2000
    np.testing.assert_array_equal(np.random.get_state()[1], state)  # the global RNG untouched


def test_cma_is_deterministic_and_respects_the_budget():
    runs = []
    for _ in range(2):
        evaluator = FakeEvaluator(lambda z: float(np.sum((z - 0.2) ** 2)))
        result = cma_search(evaluator, [0.5, 0.5, 0.5], sigma0=0.3, budget=40, seed=5)
        runs.append((result.best_z, [h["objective"] for h in evaluator.history]))
        assert len(evaluator.history) <= 40 and result.stop == "budget"
        assert all(0.0 <= v <= 1.0 for v in result.best_z)
    assert runs[0] == runs[1]  # bit for bit
    evaluator = FakeEvaluator(lambda z: float(np.sum((z - 0.2) ** 2)))
    other = cma_search(evaluator, [0.5, 0.5, 0.5], sigma0=0.3, budget=40, seed=6)
    assert other.best_z != runs[0][0]


def test_differential_evolution_in_the_unit_cube():
    evaluator = FakeEvaluator(_band_objective)
    result = de_search(evaluator, [0.5, 0.5, 0.5], budget=600, seed=2)
    assert result.best_objective < 1.0
    assert len(evaluator.history) <= 600
    assert evaluator.history[0]["objective"] == pytest.approx(_band_objective(np.full(3, 0.5)))
