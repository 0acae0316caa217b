"""The typed results model: schema 2 upgraded to 3 keeps every fact, 3 round-trips, bad
documents are refused naming the file and the key."""

import copy
import gzip
import json
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from hilqual.errors import InputError
from hilqual.results import (Results, load_results, results_from_document, schema2, upgrade,
                             write_junit, write_results)

#: results.json of a run of the bundled catalogue at seeds 0, 1, 2, written in schema 2
SCHEMA2_RUN = Path(__file__).parent / "data" / "schema2-run.json.gz"


@pytest.fixture(scope="module")
def schema2_document() -> dict:
    return json.loads(gzip.decompress(SCHEMA2_RUN.read_bytes()))


@pytest.fixture(scope="module")
def results(schema2_document) -> Results:
    return results_from_document(copy.deepcopy(schema2_document), SCHEMA2_RUN)


def test_schema2_upgraded_keeps_every_fact(schema2_document, results):
    """Written back in the shape of schema 2, the upgraded run is the schema-2 document: every
    fact schema 3 derives (summary, fidelity, the gate's required and counted verdicts, seed,
    values, measurements, passed seeds) is what schema 2 stored."""
    back = schema2(results)
    back["catalogue"].pop("overrides")  # a key this run's writer did not write yet (default {})
    assert back == schema2_document


def test_schema3_stores_each_fact_once(results):
    document = results.document()
    assert document["schema"] == 3
    for key in ("seed", "summary", "fidelity"):
        assert key not in document
    assert set(document["gate"]) == {"verdict", "strict", "regressions", "baseline",
                                     "trace_baseline", "history"}
    entry = document["experiments"][0]
    assert "trace" not in entry and "trace_seed" not in entry and entry["traces"]
    assert all("value" not in m for m in entry["metrics"].values())
    assert all(not {"measured", "passed_seeds", "counted"} & set(c) for c in entry["criteria"])


def test_derived_facts(schema2_document, results):
    assert results.seed == schema2_document["seed"]
    assert results.gate.exit_code == schema2_document["gate"]["exit_code"] == 1
    assert [r.model_dump(mode="json") for r in results.counted] == \
        schema2_document["summary"]["required_failed"]
    assert results.summary.experiments.pass_ == schema2_document["summary"]["experiments"]["pass"]


def test_round_trip(tmp_path, results):
    write_results(results, tmp_path)
    again = load_results(tmp_path)
    assert again == results
    assert json.loads((tmp_path / "results.json").read_text())["schema"] == 3


@settings(max_examples=30, deadline=None)
@given(st.lists(st.one_of(st.none(), st.floats(allow_nan=False, allow_infinity=False),
                          st.lists(st.one_of(st.none(), st.floats(allow_nan=False,
                                                                  allow_infinity=False)),
                                   min_size=1, max_size=3)), min_size=1, max_size=3))
def test_metric_values_round_trip(per_seed):
    """Any per-seed values (numbers, null, one per sweep point) survive the upgrade, the
    write and the read; the value is the first seed's."""
    document = json.loads(gzip.decompress(SCHEMA2_RUN.read_bytes()))
    metric = next(iter(document["experiments"][0]["metrics"].values()))
    metric["per_seed"], metric["value"] = per_seed, per_seed[0]
    results = results_from_document(document)
    again = results_from_document(json.loads(json.dumps(results.document())))
    first = next(iter(again.experiments[0].metrics.values()))
    assert first.per_seed == per_seed and first.value == per_seed[0]


@pytest.mark.parametrize("change, key", [
    (lambda d: d.update(schema=1), "schema"),
    (lambda d: d.update(schema=7), "schema"),
    (lambda d: d.pop("schema"), "schema"),
    (lambda d: d.pop("run_id"), "run_id"),
    (lambda d: d["experiments"][2]["metrics"].update(x={"kind": "mean", "per_seed": "a"}),
     "experiments[2].metrics.x.per_seed"),
    (lambda d: d["experiments"][1]["criteria"][0].update(verdict="maybe"),
     "experiments[1].criteria[0].verdict"),
    (lambda d: d["experiments"][0].update(colour="red"), "experiments[0].colour"),
    (lambda d: d["gate"].update(verdict=None), "gate.verdict"),
])
def test_bad_document_names_file_and_key(tmp_path, schema2_document, change, key):
    document = copy.deepcopy(schema2_document)
    change(document)
    path = tmp_path / "results.json"
    path.write_text(json.dumps(document))
    with pytest.raises(InputError) as raised:
        load_results(tmp_path)
    assert raised.value.file == str(path) and raised.value.key == key


def test_not_json_names_the_file(tmp_path):
    (tmp_path / "results.json").write_text("{")
    with pytest.raises(InputError, match="cannot read results.json") as raised:
        load_results(tmp_path)
    assert raised.value.file == str(tmp_path / "results.json")


def test_upgrade_leaves_its_input(schema2_document):
    before = copy.deepcopy(schema2_document)
    upgrade(schema2_document)
    assert schema2_document == before


def test_junit_fails_exactly_the_counted(tmp_path, results):
    """A failing case per counted verdict (criterion or H1); every other case passes or is
    skipped."""
    import xml.etree.ElementTree as ET

    root = ET.parse(write_junit(results, tmp_path)).getroot()
    failed = {(c.get("classname"), c.get("name").split(" [")[0])
              for c in root.iter("testcase") if c.find("failure") is not None}
    assert failed == {(r.experiment, f"{r.figure}:{r.metric}") for r in results.counted}
    assert int(root.get("failures")) == len(results.counted)


def test_same_reads_schema_2_and_3_alike(tmp_path, schema2_document, results):
    """``python -m hilqual.suite.same`` compares a schema-2 folder with its schema-3 copy:
    no difference; one changed value in the schema-3 copy is one difference."""
    from hilqual.suite.same import main

    (tmp_path / "two").mkdir()
    (tmp_path / "two" / "results.json").write_text(json.dumps(schema2_document))
    write_results(results, tmp_path / "three")
    assert main([str(tmp_path / "two"), str(tmp_path / "three")]) == 0
    changed = copy.deepcopy(results)
    metric = next(m for m in changed.experiments[0].metrics.values()
                  if isinstance(m.per_seed[0], float))
    metric.per_seed = [metric.per_seed[0] * 2, *metric.per_seed[1:]]
    write_results(changed, tmp_path / "three")
    assert main([str(tmp_path / "two"), str(tmp_path / "three")]) == 1
    (tmp_path / "one").mkdir()
    (tmp_path / "one" / "results.json").write_text(json.dumps({**schema2_document, "schema": 1}))
    assert main([str(tmp_path / "one"), str(tmp_path / "three")]) == 2


def test_identify_reads_measured_figures_from_schema_2_and_3_alike(tmp_path, schema2_document,
                                                                    results):
    from hilqual.identify.measured import figures_from_results

    (tmp_path / "two.json").write_text(json.dumps(schema2_document))
    write_results(results, tmp_path / "three")
    two = figures_from_results(tmp_path / "two.json", tmp_path / "two.toml")
    three = figures_from_results(tmp_path / "three" / "results.json", tmp_path / "three.toml")
    assert two.read_text().replace("two.json", "results.json") == three.read_text()


def test_a_sweep_point_without_a_trace_keeps_its_place(schema2_document):
    """A sweep point whose task wrote no trace is null in ``traces``: the others keep their
    point's index."""
    document = copy.deepcopy(schema2_document)
    sweep = next(e for e in document["experiments"] if e.get("sweep"))
    sweep["traces"][0] = sweep["trace"] = None
    results = results_from_document(document)
    entry = results.experiment(sweep["id"])
    assert entry.traces[0] is None and entry.traces[1] == sweep["traces"][1]
    assert entry.trace is None
    assert schema2(results) == {**document, "catalogue": {**document["catalogue"],
                                                          "overrides": {}}}
