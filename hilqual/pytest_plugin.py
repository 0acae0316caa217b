"""``pytest --hilqual``: the qualification catalogue as pytest items.

Registered with the ``pytest11`` entry point, so pytest loads it wherever hilqual is
installed; without ``--hilqual`` it only adds its options and collects nothing (the
project's own test run never collects the catalogue)::

    pytest --hilqual [--hilqual-rig SPEC] [--hilqual-catalogue DIR] [--hilqual-seeds N|LIST]
                     [--hilqual-strict] [--hilqual-jobs N]  [-k EXPR] [-x] [--junitxml FILE]

``SPEC`` is what ``hilqual run-suite --rig`` takes: a twin rig file or name, ``model.fmu``
or an FMU-rig file, ``traces:DIR``.  Write path options as ``--hilqual-rig=PATH``: pytest
reads its command line before it loads plugins, takes a bare ``PATH`` after an option it does
not know yet for a test path, and puts its rootdir above it.  The items are added to what
pytest collects anyway; to run the catalogue alone where pytest would also collect a test
folder (this repository's ``tests/``), name a folder without tests:
``pytest --hilqual experiments/``.

**Items.**  One per criterion, ``<experiment id>::<metric>``; where several criteria of an
experiment read one metric, the figure follows in brackets
(``S1-speed-chirp::bandwidth_90deg_hz[K3]``), and where one figure has several checks on it,
the check too (``B6-boom-stop-inertia::frequency_hz[B6-approx-inertia-250]``).  One item
``<id>::whole_record_health[H1]`` per experiment (requirement H1).  Besides the names, ``-k``
matches each item's figure id and kind (``-k K3``, ``-k requirement``) and ``hilqual``.

**Runs.**  Items of one experiment share one run: at the first of them that runs, the
experiment runs at every seed and sweep point (the tasks :func:`hilqual.suite.runner.
plan_tasks` plans for ``run-suite``) and is evaluated by :func:`hilqual.suite.verdicts.
evaluate_experiments` together with the selected experiments its reference checks read
(C2's "greater than C1"), as ``run-suite`` evaluates the same selection.  An experiment none
of whose items is selected (``-k``, ``--deselect``) never runs; ``-x`` stops before the
experiments after the first failure run.  Nothing is written: no run folder, no traces, no
history.

**Outcomes follow the gate** (:func:`hilqual.suite.verdicts.gate_failures`):

- a verdict the gate counts -- a required one (K3, Q1, Q2, H1; every fidelity criterion with
  ``--hilqual-strict``) that fails or errs, or passes at an ``expected_unfit`` experiment --
  *fails*;
- a pass *passes*;
- a fidelity miss or error, and an expected failure (``xfail`` at C1, C2, B5, Z3) end in
  ``pytest.xfail(reason)``.  xfail rather than skip: the check ran and its verdict is
  known, a skip would say it did not run; ``-x`` does not stop at it; ``-rx`` lists the
  reasons; ``--junitxml`` writes it as ``<skipped type="pytest.xfail">``, as hilqual's own
  junit.xml writes fidelity misses (skipped with the reason).

The other half of ``run-suite``'s gate, regression against a baseline run, is not checked
here (no history is read).  Bad input (catalogue, figure file, rig, seeds) is a
``pytest.UsageError`` naming the file and key (exit 4), before anything runs.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

__all__ = ["CatalogueRun", "ExperimentNode", "CriterionItem", "HealthItem", "item_names",
           "item_outcome"]

_STATE = pytest.StashKey["CatalogueRun"]()
HEALTH_NAME = "whole_record_health"


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("hilqual", "hilqual: the qualification catalogue as test items")
    group.addoption("--hilqual", action="store_true", default=False,
                    help="collect one item per criterion of the catalogue and one H1 item "
                         "per experiment")
    group.addoption("--hilqual-rig", default=None, metavar="SPEC",
                    help="the rig to qualify, as run-suite --rig: a twin rig file or name, "
                         "model.fmu, an FMU-rig file, traces:DIR (default: each "
                         "experiment's rig)")
    group.addoption("--hilqual-catalogue", default=None, metavar="DIR",
                    help="catalogue folder (default: the bundled experiments/)")
    group.addoption("--hilqual-seeds", default=None, metavar="N|LIST",
                    help="seeds as run-suite --seeds: a count (3 = 0, 1, 2, the default) "
                         "or a list (0,5,7)")
    group.addoption("--hilqual-strict", action="store_true", default=False,
                    help="fidelity verdicts are required too (run-suite --strict)")
    group.addoption("--hilqual-jobs", type=int, default=1, metavar="N",
                    help="worker processes for an experiment's runs (default 1)")


def _enabled(config: pytest.Config) -> bool:
    return bool(config.getoption("hilqual", default=False))


def pytest_report_header(config: pytest.Config) -> list[str] | None:
    if not _enabled(config):
        return None
    rig = config.getoption("hilqual_rig") or "each experiment's rig file"
    catalogue = config.getoption("hilqual_catalogue") or "the bundled experiments/"
    from hilqual.errors import InputError
    from hilqual.suite.session import parse_seeds

    try:
        seeds = ", ".join(map(str, parse_seeds(config.getoption("hilqual_seeds"))))
    except InputError:  # reported as a usage error at collection
        seeds = config.getoption("hilqual_seeds")
    return [f"hilqual: catalogue {catalogue}, rig {rig}, seeds {seeds}"]


@dataclass
class CatalogueRun:
    """The catalogue, the rig and the options of a ``--hilqual`` session, and what ran.

    ``selected`` (the experiments with a selected item) is set when collection ends; an
    experiment's task results and outcome are kept once computed (or the exception that
    stopped its run).
    """

    figures: Any
    catalogue: Any
    adapter: Any
    rig_spec: str | None
    seeds: tuple[int, ...]
    fitted: dict
    strict: bool = False
    jobs: int = 1
    selected: tuple = ()
    tasks: dict = field(default_factory=dict)
    results: dict = field(default_factory=dict)
    outcomes: dict = field(default_factory=dict)
    prepared: set = field(default_factory=set)

    @classmethod
    def load(cls, *, catalogue: str | Path | None, rig: str | None, seeds: str | None,
             strict: bool = False, jobs: int = 1) -> "CatalogueRun":
        """Validate the inputs as ``run-suite`` does (the same loaders and adapter).

        Raises
        ------
        hilqual.errors.InputError
            A bad catalogue, figure file, rig or seeds (the message names file and key).
        """
        from hilqual.adapters import make_adapter
        from hilqual.catalogue.loader import load_catalogue
        from hilqual.errors import InputError
        from hilqual.paths import DEFAULT_CATALOGUE
        from hilqual.qualify.figures import load_figures
        from hilqual.suite.session import fitted_by_experiment, parse_seeds, run_seeds

        if jobs < 1:
            raise InputError(f"--hilqual-jobs must be at least 1, got {jobs}",
                             key="--hilqual-jobs")
        figures = load_figures()
        loaded = load_catalogue(Path(catalogue) if catalogue else DEFAULT_CATALOGUE,
                                figures=figures)
        adapter = make_adapter(rig or str(loaded.experiments[0].rig_path))
        try:
            chosen_seeds = parse_seeds(seeds)
        except InputError as exc:
            raise InputError(exc.problem, key="--hilqual-seeds") from None
        return cls(figures, loaded, adapter, rig, run_seeds(adapter, chosen_seeds),
                   fitted_by_experiment(loaded.experiments, adapter), strict, jobs)

    def plan(self, experiment_ids) -> None:
        """Plan the selected experiments' tasks (a bad sweep point is an InputError now)."""
        from hilqual.suite.runner import plan_tasks

        chosen = set(experiment_ids)
        self.selected = tuple(e for e in self.catalogue.experiments if e.id in chosen)
        for experiment in self.selected:
            self.tasks[experiment.id] = plan_tasks(
                [experiment], rig_path=self.rig_spec, rig_overrides={}, experiment_overrides={},
                seeds=self.seeds, traces_dir=None, figures=self.figures,
                quiet=self.adapter.runs_quiet)

    def outcome(self, experiment_id: str):
        """The evaluated :class:`~hilqual.suite.verdicts.Outcome` of one experiment, run
        (with the experiments its reference checks read) at the first call."""
        cached = self.outcomes.get(experiment_id)
        if isinstance(cached, Exception):
            raise cached
        if cached is None:
            try:
                cached = self._evaluate(experiment_id)
            except Exception as exc:
                self.outcomes[experiment_id] = exc
                raise
            self.outcomes[experiment_id] = cached
        return cached

    def _evaluate(self, experiment_id: str):
        from hilqual.suite.verdicts import evaluate_experiments

        experiment = self.catalogue.get(experiment_id)
        needed = [experiment] + [e for e in referenced(experiment, self.selected, self.figures)
                                 if e.id != experiment_id]
        for each in needed:
            self._run(each.id)
        results = [r for each in needed for r in self.results[each.id]]
        outcomes = evaluate_experiments(needed, results, self.figures, seeds=self.seeds,
                                        fitted=self.fitted, strict=self.strict)
        return outcomes[0]

    def _run(self, experiment_id: str) -> None:
        from hilqual.suite.execute import execute

        if experiment_id in self.results:
            return
        with warnings.catch_warnings():
            # as run-suite runs them: a warning is shown (pytest records it), never raised;
            # a "filterwarnings = error" of the test project would make it the task's error
            warnings.simplefilter("default")
            self.results[experiment_id] = execute(
                self.tasks[experiment_id], preparing=self.adapter.preparing, jobs=self.jobs,
                prepared=self.prepared)[0]


def referenced(experiment, pool, figures) -> list:
    """The experiments of ``pool`` whose metrics ``experiment``'s reference checks read
    (``less/greater_than_reference = "FIG:metric"``), as the verdicts look them up."""
    from hilqual.catalogue.loader import resolve_criteria
    from hilqual.qualify.criteria import GreaterThanReference, LessThanReference

    wanted = {(rc.band.figure, rc.band.metric) for rc in resolve_criteria(experiment, figures)
              if isinstance(rc.band, (LessThanReference, GreaterThanReference))}
    return [e for e in pool if any(figure in e.figures and any(m.name == metric for m in e.metrics)
                                   for figure, metric in wanted)]


def _check_text(rc) -> str:
    """``approx``, ``trend`` ... and the sweep point of an ``at`` check (``approx-inertia-250``)."""
    text = next(iter(rc.band.expected()), "check")
    at = rc.check.at
    if at is not None:  # the key's last part and the value's number, as written
        text += f"-{at.key.rsplit('.', 1)[-1]}-{str(at.value).split()[0]}"
    return text


def item_names(resolved) -> list[str]:
    """Item names of an experiment's resolved criteria, in order, unique.

    ``metric`` alone when no other criterion reads it; ``metric[FIG]`` when several
    figures do; ``metric[FIG-check]`` when one figure has several checks on it; a count
    ``-2``, ``-3`` only if that is still not unique.
    """
    from collections import Counter

    per_metric = Counter(rc.metric for rc in resolved)
    per_figure = Counter((rc.figure, rc.metric) for rc in resolved)
    names = []
    for rc in resolved:
        if per_metric[rc.metric] == 1:
            name = rc.metric
        elif per_figure[(rc.figure, rc.metric)] == 1:
            name = f"{rc.metric}[{rc.figure}]"
        else:
            name = f"{rc.metric}[{rc.figure}-{_check_text(rc)}]"
        base, k = name, 2
        while name in names:
            name = f"{base[:-1]}-{k}]" if base.endswith("]") else f"{base}[{k}]"
            k += 1
        names.append(name)
    return names


def item_outcome(outcome: str, counted: bool) -> str:
    """The pytest outcome of a hilqual verdict: ``failed`` when the gate counts it,
    ``passed`` for a pass, ``xfailed`` otherwise (a fidelity miss or error, an expected
    failure).  ``outcome`` is pass | fail | error | xfail | xpass (docs/RESULTS.md)."""
    if counted:
        return "failed"
    return "passed" if outcome == "pass" else "xfailed"


def _conclude(outcome: str, counted: bool, message: str) -> None:
    state = item_outcome(outcome, counted)
    if state == "failed":
        pytest.fail(message, pytrace=False)
    if state == "xfailed":
        pytest.xfail(message)


class ExperimentNode(pytest.Collector):
    """One experiment of the catalogue: its criterion items and its H1 item."""

    def __init__(self, *, experiment, names, resolved, **kwargs):
        super().__init__(**kwargs)
        self.experiment, self.names, self.resolved = experiment, names, resolved
        self.extra_keyword_matches.add("hilqual")

    def collect(self):
        for index, (name, rc) in enumerate(zip(self.names, self.resolved)):
            yield CriterionItem.from_parent(self, name=name, index=index, figure=rc.figure,
                                            metric=rc.metric, kind=rc.kind)
        yield HealthItem.from_parent(self, name=f"{HEALTH_NAME}[H1]", figure="H1",
                                     metric=HEALTH_NAME, kind="requirement")


class _HilqualItem(pytest.Item):
    def __init__(self, *, figure: str, metric: str, kind: str, index: int = -1, **kwargs):
        super().__init__(**kwargs)
        self.figure, self.metric, self.kind, self.index = figure, metric, kind, index
        self.extra_keyword_matches.update({figure, kind})

    @property
    def experiment_id(self) -> str:
        return self.parent.experiment.id

    def _outcome(self):
        return self.config.stash[_STATE].outcome(self.experiment_id)

    def reportinfo(self):
        return self.path, None, f"{self.experiment_id}::{self.name}"

    def _properties(self, **values) -> None:
        self.user_properties.extend((k, "" if v is None else str(v)) for k, v in values.items())


class CriterionItem(_HilqualItem):
    """One criterion of an experiment (a figure's check on one metric), over every seed."""

    def runtest(self) -> None:
        from hilqual.qualify.text import expected_text, format_value

        criterion = self._outcome().criteria[self.index]
        verdict = criterion.verdict
        if (verdict.figure, verdict.metric) != (self.figure, self.metric):
            raise RuntimeError(f"criterion {self.index} of {self.experiment_id} is "
                               f"{verdict.figure}:{verdict.metric}, expected "
                               f"{self.figure}:{self.metric}")
        unit = self.parent.experiment.metric(self.metric).unit
        self._properties(figure=verdict.figure, kind=verdict.kind, outcome=criterion.outcome,
                         provenance=criterion.provenance, required=criterion.required,
                         passed_seeds=criterion.passed_seeds, measured=verdict.measured,
                         expected=verdict.expected)
        message = (f"{verdict.figure} {verdict.kind} [{criterion.outcome}, "
                   f"{criterion.provenance}, {criterion.passed_seeds} seeds"
                   f"{', required' if criterion.required else ''}]: measured "
                   f"{format_value(verdict.measured, unit)}, expected "
                   f"{expected_text(verdict.expected, unit)}"
                   + (f": {verdict.reason}" if verdict.reason else ""))
        _conclude(criterion.outcome, criterion.counted, message)


class HealthItem(_HilqualItem):
    """H1 of an experiment: the whole-record health of every run (every seed and point)."""

    def runtest(self) -> None:
        health = self._outcome().health
        healthy = sum(v == "pass" for _, _, v in health.runs)
        self._properties(figure="H1", kind="requirement", outcome=health.outcome,
                         passed_seeds=f"{healthy}/{len(health.runs)}")
        message = (f"H1 requirement [{health.outcome}, {healthy}/{len(health.runs)} runs "
                   f"healthy]: {health.reason}")
        _conclude(health.outcome, health.counted, message)


def _experiment_nodes(session: pytest.Session, run: CatalogueRun) -> list[ExperimentNode]:
    from hilqual.catalogue.loader import resolve_criteria

    nodes = []
    for experiment in run.catalogue.experiments:
        resolved = resolve_criteria(experiment, run.figures)
        nodes.append(ExperimentNode.from_parent(
            session, name=experiment.id, nodeid=experiment.id, path=Path(experiment.source),
            experiment=experiment, names=item_names(resolved), resolved=resolved))
    return nodes


def _usage_error(exc) -> pytest.UsageError:
    return pytest.UsageError(f"hilqual: {exc}")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(session: pytest.Session, config: pytest.Config,
                                  items: list[pytest.Item]) -> None:
    """Add the catalogue's items before ``-k``, ``-m`` and ``--deselect`` choose among them."""
    if not _enabled(config):
        return
    from hilqual.errors import InputError

    try:
        run = CatalogueRun.load(catalogue=config.getoption("hilqual_catalogue"),
                                rig=config.getoption("hilqual_rig"),
                                seeds=config.getoption("hilqual_seeds"),
                                strict=config.getoption("hilqual_strict"),
                                jobs=config.getoption("hilqual_jobs"))
    except InputError as exc:
        raise _usage_error(exc) from None
    config.stash[_STATE] = run
    for node in _experiment_nodes(session, run):
        items.extend(session.genitems(node))


def pytest_collection_finish(session: pytest.Session) -> None:
    """Plan the tasks of the experiments that kept a selected item (only those run)."""
    run = session.config.stash.get(_STATE, None)
    if run is None:
        return
    from hilqual.errors import InputError

    chosen = {item.experiment_id for item in session.items if isinstance(item, _HilqualItem)}
    try:
        run.plan(chosen)
    except InputError as exc:
        raise _usage_error(exc) from None


def pytest_terminal_summary(terminalreporter, exitstatus, config: pytest.Config) -> None:
    run = config.stash.get(_STATE, None)
    if run is None or config.option.collectonly:
        return
    terminalreporter.write_line(
        f"hilqual: {len(run.results)} of {len(run.catalogue.experiments)} experiments run at seeds "
        f"{', '.join(map(str, run.seeds))} on {run.adapter.describe().get('name', run.rig_spec)}; "
        "failed items are the verdicts the gate counts (no regression check: that is "
        "hilqual run-suite's)")
