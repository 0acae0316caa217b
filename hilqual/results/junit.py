"""junit.xml of a run, written from its typed results (atomically, as results.json).

junit.xml agrees with the gate: a test case *fails* exactly when the gate counts it (a
required verdict -- K3, Q1, Q2, H1, or any fidelity one with ``--strict`` -- that fails,
errs or passes unexpectedly).  Fidelity misses and expected failures are *skipped* with
their reason, so a CI system shows them without counting them; a test case per criterion
and one H1 case per experiment.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from hilqual.fileio import write_atomic
from hilqual.results.model import HEALTH_FIGURE, Results

__all__ = ["write_junit"]

_TRACE_STATES = {"pass": "pass", "fail": "failure", "not compared": "skipped"}


class _Suite:
    """One ``testsuite`` element and its counts."""

    def __init__(self, root, name: str, **attributes):
        self.element = ET.SubElement(root, "testsuite", name=name, **attributes)
        self.counts = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}

    def case(self, classname: str, name: str, state: str, message: str) -> None:
        case = ET.SubElement(self.element, "testcase", classname=classname, name=name)
        self.counts["tests"] += 1
        if state == "failure":
            self.counts["failures"] += 1
            ET.SubElement(case, "failure", message=message)
        elif state == "skipped":
            self.counts["skipped"] += 1
            ET.SubElement(case, "skipped", message=message)
        else:
            ET.SubElement(case, "system-out").text = message

    def close(self, totals: dict) -> None:
        """The counts as the suite's attributes, added to the totals."""
        for k, v in self.counts.items():
            self.element.set(k, str(v))
            totals[k] += v


def _state(counted: bool, outcome: str) -> str:
    if counted:
        return "failure"
    return "pass" if outcome == "pass" else "skipped"


def _experiment_suites(root, results: Results, totals: dict) -> None:
    for exp in results.experiments:
        suite = _Suite(root, exp.id, time=str(exp.wall_s))
        for c in exp.criteria:
            message = (f"[{c.outcome or c.verdict}, {c.provenance}, {c.passed_seeds} seeds] "
                       f"measured {c.measured}, expected {c.expected}: {c.reason}")
            suite.case(exp.id, f"{c.figure}:{c.metric} [{c.kind}]",
                       _state(c.counted, c.outcome or c.verdict), message)
        health = exp.health
        suite.case(exp.id, f"{HEALTH_FIGURE}:whole_record_health [requirement]",
                   _state(health.counted, health.outcome),
                   f"[{health.outcome}] {health.reason}")
        suite.close(totals)


def _trace_suite(root, results: Results, totals: dict) -> None:
    """One case per compared signal (hilqual.baselines): a signal that left its tube fails,
    one that could not be compared is skipped with the reason."""
    if not results.trace_counts.compared:
        return  # nothing approved to compare with: no case to show
    suite = _Suite(root, "trace baselines")
    for exp in results.experiments:
        for e in exp.trace_comparisons:
            suite.case(exp.id, f"{e['trace']}: {e['signal']} [tube]", _TRACE_STATES[e["status"]],
                       f"[{e['status']}] {e['reason']}")
    suite.close(totals)


def write_junit(results: Results, run_dir: Path, *, no_links: bool = False) -> Path:
    """junit.xml: a test suite per experiment, a test case per criterion and one for H1.

    A case fails exactly when the gate counts it; fidelity misses and expected failures
    (xfail) are skipped with their reason (see the module docstring).  A suite "regressions"
    holds a failing case per regressed metric, "trace baselines" a case per compared trace
    signal (failed when it left its tube), "history" a failing case when the run could not
    be recorded.
    """
    root = ET.Element("testsuites", name="hilqual", tests="0", failures="0", errors="0",
                      skipped="0")
    totals = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
    _experiment_suites(root, results, totals)
    if results.gate.regressions:  # the gate counts every regression: each is a failing case
        suite = _Suite(root, "regressions")
        for r in results.gate.regressions:
            suite.case("regressions", f"{r.experiment}[{r.point}] seed {r.seed}: {r.metric}",
                       "failure", r.reason)
        suite.close(totals)
    _trace_suite(root, results, totals)
    history = results.gate.history
    if history is not None and history.error:  # not recorded: the gate fails, say so here
        suite = _Suite(root, "history")
        suite.case("history", f"recorded in {history.file}", "failure", history.error)
        suite.close(totals)
    for k, v in totals.items():
        root.set(k, str(v))
    path = Path(run_dir) / "junit.xml"
    write_atomic(path, ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n",
                 no_links=no_links)
    return path
