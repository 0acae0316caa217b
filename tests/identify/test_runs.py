"""Whole identifications on the S3 speed step: resumable, the same on every executor, and the
folder they write."""

from __future__ import annotations

import json
import shutil
import sqlite3
from pathlib import Path

import pytest

from hilqual.identify import load_identify_spec, run_identification
from hilqual.identify.store import DB_NAME, count_evaluations
from hilqual.rig import load_rig

from identify_helpers import spec_text


def _rows(out: Path) -> list[tuple]:
    """Every evaluation (wall time aside), by vector."""
    connection = sqlite3.connect(out / DB_NAME)
    try:
        return list(connection.execute(
            "SELECT fingerprint, vector, z, parameter_values, objective, terms, metrics, health,"
            " errors FROM evaluations ORDER BY vector"))
    finally:
        connection.close()


def _found(run) -> tuple:
    s = run.summary
    return ([p["identified"] for p in s["parameters"]], s["objective"]["best"],
            [p["standard_error_z"] for p in s["parameters"]])


@pytest.fixture(scope="module")
def spec(tmp_path_factory, s3_figures):
    path = tmp_path_factory.mktemp("spec") / "s3.toml"
    path.write_text(spec_text(s3_figures, budget=18), encoding="utf-8")
    return load_identify_spec(path)


@pytest.fixture(scope="module")
def inline(spec, tmp_path_factory):
    out = tmp_path_factory.mktemp("inline")
    run = run_identification(spec, out)
    assert run.executor == "inline" and run.reused == 0
    return out, run


def test_the_folder(inline, spec):
    out, run = inline
    s = run.summary
    assert run.computed == count_evaluations(out)  # prior + 18 asked + 1 + 4 around the optimum
    assert s["search"]["evaluations"] == 18 and s["search"]["batch"] == 6
    assert s["objective"]["best"] <= s["objective"]["prior"]
    assert s["objective"]["prior"] > 0          # the nominal twin misses the 45 ms band
    for name in ("summary.json", "convergence.csv", "identify.html", "gatech-2005-identified.toml",
                 "plots/convergence.svg", "plots/identifiability.svg"):
        assert (out / name).is_file(), name
    rig = load_rig(out / "gatech-2005-identified.toml")     # the rig-file loader takes it
    assert rig.fitted_to["amplifier.torque_time_constant"] == ("S3",)
    convergence = (out / "convergence.csv").read_text().splitlines()
    assert convergence[0] == "n,batch,objective,best" and len(convergence) == 19
    best = [float(line.split(",")[3]) for line in convergence[1:]]
    assert best == sorted(best, reverse=True)                # best so far never rises
    html = (out / "identify.html").read_text(encoding="utf-8")
    assert "S3 test identification" in html and "<script" not in html
    rows = s["verdicts"]["rows"]
    assert {(r["role"], r["figure"]) for r in rows} >= {("training", "S3"), ("held_out", "S4")}
    assert json.loads((out / "summary.json").read_text())["id"] == "s3"
    assert s["held_out_on_training_records"] == ["S4"]      # S4 is read off the S3 record
    assert "not an independent test" in html


def test_an_interrupted_run_resumes_without_repeating(spec, inline, tmp_path):
    _, full = inline
    out = tmp_path / "cut"

    def interrupt(computed, reused):
        if computed == 7:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_identification(spec, out, progress=interrupt)
    assert count_evaluations(out) == 7                       # every finished one was kept
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(DB_NAME)) == []
    again = run_identification(spec, out)
    assert again.reused == 7 and again.computed == full.computed - 7
    assert _found(again) == _found(full)                     # the very path of an unbroken run
    assert _rows(out) == _rows(inline[0])


def test_a_larger_budget_extends_the_search(spec, inline, tmp_path):
    out = tmp_path / "extended"
    shutil.copytree(inline[0], out)
    bigger = spec.model_copy(update={"budget": 24})
    extended = run_identification(bigger, out)
    assert extended.reused >= 18                             # the first 18 asked are the same
    assert extended.summary["search"]["evaluations"] == 24


def test_local_pool_equals_one_process(spec, inline, tmp_path):
    run = run_identification(spec, tmp_path, jobs=2)
    assert run.executor == "local"
    assert _rows(tmp_path) == _rows(inline[0]) and _found(run) == _found(inline[1])


def test_dask_local_cluster_equals_local_pool(spec, inline, tmp_path):
    """A Dask LocalCluster gives the same result as the local pool for the same seed."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=":0") as cluster:  # any free port
        run = run_identification(spec, tmp_path, scheduler=cluster.scheduler_address)
        assert run.executor == "dask"
    assert _rows(tmp_path) == _rows(inline[0]) and _found(run) == _found(inline[1])
