"""The one study path (:func:`hilqual.suite.study.run_study`) on a study of its own: each
rig prepared once, a failed rig's tasks the study's error results, results recorded with
their plan index as they finish, ``close`` also on an interruption, and the same answer
for any number of workers."""

from dataclasses import dataclass, field

import pytest

import hilqual.suite.runner as runner
from hilqual.suite.study import Study, run_study


@dataclass(frozen=True)
class _Task:
    n: int
    rig_path: str
    rig_overrides: dict = field(default_factory=dict)


def square(context, task):
    """The study's worker: a module-level function of plain values."""
    if task.n == context["stop_at"]:
        raise KeyboardInterrupt
    return task.n * task.n


class Squares(Study):
    def __init__(self, rigs, stop_at=None):
        self.tasks = [_Task(n, rig) for n, rig in enumerate(rigs)]
        self.stop_at, self.results, self.order, self.closed = stop_at, {}, [], False

    def plan(self):
        return self.tasks

    def work(self):
        return square, {"stop_at": self.stop_at}

    def preparing(self, key):
        return "nothing much"

    def failed(self, task, why):
        return why

    def record(self, index, task, result):
        assert self.tasks[index] is task
        self.results[index] = result
        self.order.append(index)

    def close(self):
        self.closed = True

    def evaluate(self):
        return [self.results[i] for i in range(len(self.tasks))]


@pytest.fixture
def prepared(monkeypatch):
    calls = []

    def prepare_rig(path, overrides):
        calls.append(path)
        if path == "broken.toml":
            raise ValueError("it diverged")

    monkeypatch.setattr(runner, "prepare_rig", prepare_rig)
    import hilqual.timings  # a faked preparation is no measurement of this machine's
    monkeypatch.setattr(hilqual.timings, "record", lambda stage, seconds: None)
    return calls


def test_each_rig_is_prepared_once_and_a_failed_rig_gives_error_results(prepared):
    study = Squares(["a.toml", "broken.toml", "a.toml", "b.toml"])
    lines = []
    answer = run_study(study, stage=lines.append)
    assert sorted(prepared) == ["a.toml", "b.toml", "broken.toml"]
    assert answer[0] == 0 and answer[2] == 4 and answer[3] == 9
    assert answer[1] == "preparing broken.toml failed: ValueError: it diverged"
    assert "preparing a.toml: nothing much" in lines[0] and study.closed


def test_rigs_prepared_before_are_not_prepared_again(prepared):
    done = {("a.toml", ())}
    run_study(Squares(["a.toml", "b.toml"]), prepared=done)
    assert prepared == ["b.toml"] and done == {("a.toml", ()), ("b.toml", ())}


def test_an_interruption_closes_the_study_and_propagates(prepared):
    study = Squares(["a.toml"] * 5, stop_at=3)
    with pytest.raises(KeyboardInterrupt):
        run_study(study)
    assert study.order == [0, 1, 2] and study.closed


def test_two_workers_give_what_one_gives(prepared):
    one = run_study(Squares(["a.toml"] * 6))
    assert run_study(Squares(["a.toml"] * 6), jobs=2) == one == [n * n for n in range(6)]
