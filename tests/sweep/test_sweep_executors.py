"""The same seeds give the same numbers whatever the executor and the number of workers."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest

from hilqual.sweep import load_sweep_spec, run_sweep


def _rows(out: Path) -> list[tuple]:
    """Everything a sample computed (wall time and trace path aside), in index order."""
    connection = sqlite3.connect(out / "samples.sqlite")
    try:
        return list(connection.execute(
            "SELECT idx, grid_point, noise_seed, overrides, parameter_values, metrics, reasons,"
            " verdicts, error FROM samples ORDER BY idx"))
    finally:
        connection.close()


@pytest.fixture(scope="module")
def spec(tmp_path_factory, spec_text):
    path = tmp_path_factory.mktemp("spec") / "sweep.toml"
    path.write_text(spec_text, encoding="utf-8")
    return load_sweep_spec(path)


@pytest.fixture(scope="module")
def local_pool_rows(spec, tmp_path_factory):
    out = tmp_path_factory.mktemp("pool")
    run = run_sweep(spec, out, jobs=2, plots=False)
    assert run.executor == "local" and run.computed == spec.total_samples
    return _rows(out)


def test_local_pool_equals_one_process(spec, local_pool_rows, tmp_path):
    run = run_sweep(spec, tmp_path, jobs=1, plots=False)
    assert run.executor == "inline"
    assert _rows(tmp_path) == local_pool_rows
    metrics = [json.loads(row[5]) for row in local_pool_rows]
    assert all(m["settling_time_s"] is not None for m in metrics)
    assert len({m["settling_time_s"] for m in metrics}) > 1  # the samples do differ


def test_dask_local_cluster_equals_local_pool(spec, local_pool_rows, tmp_path):
    """A Dask LocalCluster with 2 workers gets metrics identical to the local pool."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=":0") as cluster:  # any free port
        run = run_sweep(spec, tmp_path, scheduler=cluster.scheduler_address, plots=False)
        assert run.executor == "dask"
    assert run.computed == spec.total_samples
    assert _rows(tmp_path) == local_pool_rows


def test_dask_from_the_environment_variable(spec, local_pool_rows, tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, processes=True, threads_per_worker=1,
                                  dashboard_address=":0") as cluster:  # any free port
        monkeypatch.setenv("HILQUAL_DASK_SCHEDULER", cluster.scheduler_address)
        run = run_sweep(spec, tmp_path, jobs=2, plots=False)
        assert run.executor == "dask"
    assert _rows(tmp_path) == local_pool_rows


def test_same_seed_same_summary_other_seed_other_numbers(spec, local_pool_rows, tmp_path):
    again = run_sweep(spec, tmp_path / "a", jobs=1, plots=False)
    other_spec = spec.model_copy(update={"seed": spec.seed + 1})
    other = run_sweep(other_spec, tmp_path / "b", jobs=1, plots=False)
    assert _rows(tmp_path / "a") == local_pool_rows
    assert again.summary["metrics"] == run_sweep(spec, tmp_path / "a", plots=False).summary["metrics"]
    assert _rows(tmp_path / "b") != local_pool_rows
    assert other.summary["metrics"] != again.summary["metrics"]


def _new_text_in_a_forked_child(queue, text: str, target: str) -> None:
    """In a forked child: parse a quantity text nobody asked before, with building a unit
    registry forbidden (what a pool worker does with a sample's drawn value)."""
    from hilqual import _units_pint
    from hilqual.units import quantity_problem

    def refuse():
        raise AssertionError("the worker built its own unit registry")

    _units_pint._new_registry = refuse
    try:
        queue.put(quantity_problem(text, target))
    except AssertionError as exc:
        queue.put(str(exc))


def _in_a_forked_child(text: str, target: str):
    import multiprocessing

    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    child = context.Process(target=_new_text_in_a_forked_child, args=(queue, text, target))
    child.start()
    answer = queue.get(timeout=60)
    child.join()
    return answer


@pytest.fixture
def no_registry(monkeypatch):
    """This process as one that has not built pint's registry (restored afterwards)."""
    from hilqual import _units_pint

    monkeypatch.setitem(_units_pint._state, "registry", None)
    monkeypatch.setitem(_units_pint._state, "asked", list(_units_pint._state["asked"]))
    return _units_pint._state


def test_workers_answer_sampled_numbers_of_a_known_unit_without_pint(spec, no_registry):
    """The spec's checks asked each sampled unit's factor here: a worker forked afterwards
    answers a new number in that unit as the number times the factor, building no registry,
    and warm_for_workers builds none for such a sweep (but imports scipy.optimize)."""
    import sys

    from hilqual.sweep.runner import prepare_sweep, warm_for_workers

    prepared = prepare_sweep(spec)
    assert not prepared.samples_need_pint
    warm_for_workers(prepared)
    assert "scipy.optimize" in sys.modules
    assert _in_a_forked_child("1234567.890123 Pa", "Pa") == (1234567.890123, None)


def test_workers_inherit_the_registry_when_a_sampled_unit_needs_pint(spec, no_registry):
    """A sampled value in an offset unit converted to another (degF for the oil's degC) is
    answered by pint text by text: warm_for_workers builds the registry here, and a forked
    worker answers a new text with it."""
    from hilqual.sweep.runner import prepare_sweep, warm_for_workers

    fahrenheit = spec.model_copy(update={"parameters": {
        **spec.parameters, "setup.oil_temperature": spec.parameters[
            "setup.oil_temperature"].model_copy(update={"low": 77.0, "high": 109.0,
                                                        "unit": "degF"})}})
    prepared = prepare_sweep(fahrenheit)
    assert prepared.samples_need_pint
    warm_for_workers(prepared)
    assert no_registry["registry"] is not None
    value, problem = _in_a_forked_child("95.123456 degF", "degC")
    assert problem is None and value == pytest.approx(35.06858666, rel=1e-9)


def test_the_samples_answers_are_not_kept_for_the_unit_memo(spec, tmp_path, monkeypatch):
    """The samples run under _units_pint.unremembered (their values are asked by no later
    process); the memo learns again once they are done."""
    from hilqual import _units_pint
    from hilqual.sweep import runner

    seen = []
    real = runner.run_study

    def spying(*args, **kwargs):
        seen.append(_units_pint._state["learn"])
        return real(*args, **kwargs)

    monkeypatch.setattr(runner, "run_study", spying)
    run_sweep(spec, tmp_path, jobs=1, plots=False)
    assert seen == [False] and _units_pint._state["learn"] is True
