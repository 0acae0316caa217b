"""The unit parser's answers remembered on disk: pint's own numbers, to the bit, and a process
whose texts were all seen before does not import pint."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

from hilqual import _quantities, _units_pint, units

TEXTS = [("300 psi", "[pressure]"), ("2.1 gpm", "[length] ** 3 / [time]"),
         ("0.1 normalized", "rad/s"), ("30 degC", "degC"), ("30000 lb", "[mass]"),
         ("600 lbf/normalized", "[force] * [time]"), ("3 foo", "[length]"),
         ("300 psi", "[length]"), ("7", "dimensionless"), ("-0.0 s", "[time]")]

CHILD = textwrap.dedent("""
    import json, sys
    from hilqual import units
    texts = json.loads(sys.argv[1])
    answers = [units.quantity_problem(text, target) for text, target in texts]
    answers.append(units.parse_any_quantity("250 kg*m^2"))
    answers.append(units.convert(2.0, "psi", "Pa"))
    answers.append(units.magnitude_as("600 lbf/normalized", "N/normalized"))
    print(json.dumps({"answers": [repr(a) for a in answers], "pint": "pint" in sys.modules}))
""")


def _child(cache, texts) -> dict:
    env = dict(os.environ, HILQUAL_CACHE_DIR=str(cache))
    done = subprocess.run([sys.executable, "-c", CHILD, json.dumps(texts)], env=env,
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout)


def test_a_second_process_answers_the_same_without_pint(tmp_path):
    first = _child(tmp_path, TEXTS)
    second = _child(tmp_path, TEXTS)
    assert first["pint"] and not second["pint"]
    assert second["answers"] == first["answers"]
    memo = list(tmp_path.glob("units-*.json"))
    assert len(memo) == 1 and json.loads(memo[0].read_text())["chain"]


def test_a_new_text_builds_the_registry_and_is_remembered(tmp_path):
    _child(tmp_path, TEXTS[:2])
    assert _child(tmp_path, TEXTS[:3])["pint"]
    assert not _child(tmp_path, TEXTS[:3])["pint"]


def test_an_unreadable_memo_is_ignored_and_replaced(tmp_path):
    first = _child(tmp_path, TEXTS)
    for memo in tmp_path.glob("units-*.json"):
        memo.write_text("{not json")
    again = _child(tmp_path, TEXTS)
    assert again["pint"] and again["answers"] == first["answers"]
    assert not _child(tmp_path, TEXTS)["pint"]


@pytest.mark.parametrize("text,target", TEXTS)
def test_remembered_answers_are_pints(text, target):
    assert units.quantity_problem(text, target) == _quantities._parse(text, target)


def test_magnitude_as_is_pints_expression_parse():
    ureg = units.registry()
    for text, unit in (("600 lbf/normalized", "N/normalized"),
                       ("30000 lbf*s/normalized", "N*s/normalized")):
        assert units.magnitude_as(text, unit) == ureg.Quantity(text).m_as(unit)


ORDER = [("0.0181 in*lbf*s^2", "[length] ** 2 * [mass]"), ("0.0181 lbf*in*s^2", "kg*m^2")]


def test_answers_are_those_of_the_same_questions_asked_in_the_same_order(tmp_path):
    """pint may answer a text differently after another (a compound unit's factor is cached
    under a key that both orders of its factors share): a remembered answer is the one a
    process without the memo gets, whatever the memo holds."""
    fresh = {n: _child(tmp_path / f"fresh{n}", ORDER[-n:])["answers"] for n in (1, 2)}
    shared = tmp_path / "shared"
    assert _child(shared, ORDER[-1:])["answers"] == fresh[1]
    assert _child(shared, ORDER[:1])["pint"]
    second = _child(shared, ORDER)  # the first text remembered, the second asked after it
    assert second["pint"] and second["answers"] == fresh[2]
    again = _child(shared, ORDER)
    assert not again["pint"] and again["answers"] == fresh[2]
    assert _child(shared, ORDER[-1:])["answers"] == fresh[1]


def _memo_state(monkeypatch, cache):
    monkeypatch.setenv("HILQUAL_CACHE_DIR", str(cache))
    for key, value in {"digest": "d", "path": None, "tables": None, "dirty": False,
                       "hooked": True, "unique": False}.items():
        monkeypatch.setitem(_units_pint._state, key, value)


def test_the_memo_keeps_at_most_its_limit(tmp_path, monkeypatch):
    monkeypatch.setattr(_units_pint, "LIMIT", 3)
    _memo_state(monkeypatch, tmp_path)
    for k in range(5):
        _units_pint._remember(f"k{k}", (float(k), None))
    _units_pint.save()
    kept = json.loads((tmp_path / "units-d.json").read_text())["chain"]
    assert kept == {"k2": [2.0, None], "k3": [3.0, None], "k4": [4.0, None]}


def test_a_folder_that_cannot_be_written_is_left_alone(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    _memo_state(monkeypatch, blocker)
    _units_pint._remember("k", (1.0, None))
    _units_pint.save()
    assert blocker.read_text() == ""


def _parse_in_worker(text):
    units.quantity_problem(text, "degC")


def _celsius(fahrenheit: float) -> float:
    return (fahrenheit - 32.0) * 5.0 / 9.0


# the texts of these tests are in degF, asked in degC: an offset conversion, so pint answers
# each text as a whole (a number in a unit of a plain factor asks only the factor, once)


def test_a_forked_workers_new_answers_are_saved_when_it_ends(tmp_path, monkeypatch):
    import multiprocessing

    monkeypatch.setenv("HILQUAL_CACHE_DIR", str(tmp_path))
    monkeypatch.setitem(_units_pint._state, "unique", False)  # as a process of its own
    worker = multiprocessing.get_context("fork").Process(target=_parse_in_worker,
                                                          args=("123.25 degF",))
    worker.start()
    worker.join()
    assert worker.exitcode == 0
    saved = json.loads(_units_pint.memo_path().read_text())["chain"]
    assert list(_quantities._parse("123.25 degF", "degC")) in saved.values()


def test_answers_found_unremembered_are_not_saved_nor_by_a_worker_forked_meanwhile(
        tmp_path, monkeypatch):
    """A sweep's sampled values are pint's answers all the same, but the memo does not keep
    them (in this process or in a pool's worker forked meanwhile): no later process asks
    them, and they would push out the answers it does ask.  Nor is any answer after them:
    no other process asks the same questions in the same order.  A question about a unit
    asked before them is kept as ever."""
    import multiprocessing

    monkeypatch.setenv("HILQUAL_CACHE_DIR", str(tmp_path))
    monkeypatch.setitem(_units_pint._state, "unique", False)  # restored afterwards
    with _units_pint.unremembered():
        speed = units.quantity_problem("5 furlong/fortnight", "m/s")[0]  # the unit's factor
        assert units.quantity_problem("321.75 degF", "degC")[0] == \
            pytest.approx(_celsius(321.75))
        worker = multiprocessing.get_context("fork").Process(target=_parse_in_worker,
                                                              args=("123.5 degF",))
        worker.start()
        worker.join()
    assert worker.exitcode == 0
    units.quantity_problem("77.25 degF", "degC")   # after them: a sequence of this process
    _units_pint.save()

    def saved() -> list:
        path = _units_pint.memo_path()
        chains = json.loads(path.read_text())["chain"] if path.exists() else {}
        return [v[0] for v in chains.values() if isinstance(v[0], float)]

    assert pytest.approx(speed / 5) in saved()
    assert not [v for v in saved() if v in (pytest.approx(_celsius(321.75)),
                                             pytest.approx(_celsius(123.5)),
                                             pytest.approx(_celsius(77.25)))]
