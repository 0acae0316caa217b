"""What a person reads: progress while the suite runs and the summary at the end.

On a terminal (and not under CI) a rich progress bar and table; otherwise plain lines, one
per finished task and one per verdict, so CI logs stay readable.  The summary leads with the
verdicts (the reason next to every fail and error, long names wrapped, not cut), then the
fidelity score by provenance, the baseline, the history and the gate.

Three levels (``--quiet``, default, ``--verbose``):

- *quiet*: no progress; only what fails the gate (each with its reason), a run that was not
  recorded, the gate line and the report paths;
- *default*: progress (the stages -- engine compilation, calibration, report rendering --
  and the experiments), the whole verdict table, fidelity, baseline, gate, report paths;
- *verbose*: also one line per finished task with its wall time, and each stage's time, even
  on a terminal.
"""

from __future__ import annotations

import sys
from typing import Sequence

from hilqual.qualify.figures import FigureTable
from hilqual.qualify.text import expected_text, format_value
from hilqual.suite.verdicts import HEALTH_FIGURE, Outcome

__all__ = ["Progress", "summary_rows", "print_summary", "fidelity_lines", "baseline_line",
           "history_line", "trace_lines", "QUIET", "NORMAL", "VERBOSE"]


QUIET, NORMAL, VERBOSE = -1, 0, 1


class Progress:
    """Called by the runner as each task ends; :meth:`stage` for the steps between."""

    def __init__(self, plain: bool, stream=None, verbosity: int = NORMAL):
        # sys.stderr when called, not at import: an in-process caller may have replaced it
        self.plain, self.stream, self._bar = plain, stream or sys.stderr, None
        self.verbosity = verbosity

    def stage(self, text: str) -> None:
        """A step that is not an experiment (compiling, calibrating, rendering)."""
        if self.verbosity <= QUIET:
            return
        if self._bar is not None:
            self._bar.update(self._task, description=text if len(text) < 70 else
                             text[:67] + "...")
            if self.verbosity >= VERBOSE:
                self._bar.console.print(text)
        else:
            print(text, file=self.stream, flush=True)

    def __enter__(self):
        if not self.plain and self.verbosity > QUIET:
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn
            from rich.progress import Progress as RichProgress

            self._bar = RichProgress(TextColumn("{task.description}"), BarColumn(),
                                     MofNCompleteColumn(), TimeElapsedColumn(),
                                     transient=True)
            self._bar.__enter__()
            self._task = self._bar.add_task("running experiments", total=None)
        return self

    def __exit__(self, *exc):
        if self._bar is not None:
            self._bar.__exit__(*exc)

    def __call__(self, task, result, done: int, total: int) -> None:
        if self.verbosity <= QUIET:
            return
        state = "error" if result.error else "done"
        label = task.experiment_id + (f" [point {task.point}]" if task.point_values else "")
        label += " quiet re-run" if getattr(task, "quiet", False) else f" seed {task.run_seed}"
        if self._bar is not None:
            self._bar.update(self._task, total=total, completed=done,
                             description=f"{label} {state}")
            if self.verbosity >= VERBOSE:
                self._bar.console.print(f"[{done}/{total}] {label}: {state} "
                                        f"({result.wall_s:.2f} s)")
        else:
            print(f"[{done}/{total}] {label}: {state} ({result.wall_s:.2f} s)",
                  file=self.stream, flush=True)


def summary_rows(outcomes: Sequence[Outcome]) -> list[tuple]:
    """(figure, experiment, metric, measured, expected, provenance, seeds, required, verdict,
    reason) per criterion, then H1 per experiment."""
    rows = []
    for o in outcomes:
        for c in o.criteria:
            v = c.verdict
            verdict = c.outcome if c.required else v.verdict
            reason = "" if v.verdict == "pass" else v.reason
            rows.append((v.figure, o.experiment.id, v.metric, format_value(v.measured),
                         expected_text(v.expected), c.provenance, c.passed_seeds,
                         "yes" if c.required else "", verdict, reason))
        h = o.health
        healthy = sum(r[2] == "pass" for r in h.runs)
        rows.append((HEALTH_FIGURE, o.experiment.id, "whole_record_health", h.verdict,
                     "all hold", "requirement", f"{healthy}/{len(h.runs)}", "yes", h.outcome,
                     "" if h.verdict == "pass" else h.reason))
    return rows


def fidelity_lines(document: dict) -> list[str]:
    """The fidelity score by provenance, predicted first."""
    f = document["fidelity"]
    lines = []
    for name, label in (("predicted", "predicted"), ("fitted", "fitted (a value was chosen with "
                        "the figure)"), ("configuration", "configuration (rig-file values read "
                        "back, not fidelity)"), ("user", "user criteria")):
        b = f[name]
        if b["total"]:
            lines.append(f"  {label}: {b['pass']}/{b['total']} pass, {b['fail']} fail, "
                         f"{b['error']} error")
    return lines


def baseline_line(baseline: dict | None) -> str:
    if not baseline:
        return ("baseline: none (no accepted full run with this catalogue, rig file and seeds; "
                "accept one with `hilqual approve RUN_DIR`)")
    return f"baseline: {baseline['run_id']} ({baseline.get('started_at') or 'date unknown'}, " \
           f"{baseline.get('source', 'history')})"


def _uncovered(outcomes: Sequence[Outcome], figures: FigureTable) -> list[str]:
    covered = {v.figure for o in outcomes for v in o.verdicts} | {HEALTH_FIGURE}
    return [f"{f} ({figures[f].kind})" for f in figures if f not in covered]


def _table(rows: list[tuple], header: tuple, plain: bool, stream) -> None:
    if plain:
        widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header) - 1)]
        for row in [header, *rows]:
            cells = [str(c).ljust(w) for c, w in zip(row[:-1], widths)]
            line = "  ".join(cells).rstrip()
            print(f"{line}  {row[-1]}".rstrip() if row[-1] else line, file=stream)
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title="hilqual qualification summary")
    for name in header:
        table.add_column(name, overflow="fold")
    colours = {"pass": "green", "fail": "red", "error": "yellow", "xfail": "blue",
               "xpass": "magenta"}
    for row in rows:
        verdict = row[-2]
        table.add_row(*row[:-2], f"[{colours.get(verdict, 'white')}]{verdict}[/]", row[-1])
    Console(file=stream).print(table)


def trace_lines(document: dict) -> list[str]:
    """One line per signal that left its tube, then what was compared (hilqual.baselines)."""
    gate = document.get("gate", {})
    lines = [f"REGRESSED TRACE {r['experiment']} {r['trace']} {r['signal']}: {r['reason']}"
             for r in gate.get("trace_regressions") or []]
    done = gate.get("trace_baseline") or {}
    if not done.get("folder"):
        return [*lines, "trace baselines: not compared (--no-trace-baseline, or hilqual run)"]
    if not done.get("compared"):
        return [*lines, f"trace baselines: none compared, {done.get('not_compared', 0)} signals "
                        f"without an approved trace of this seed and experiment file in "
                        f"{done['folder']} (hilqual approve RUN_DIR keeps them)"]
    return [*lines, f"trace baselines: {done['compared']} signals compared with "
                    f"{done['folder']}, {done['left_tube']} out of their tubes, "
                    f"{done.get('not_compared', 0)} not compared"]


def history_line(document: dict) -> str | None:
    """Where the run was recorded, or why it was not (None: not a recording command)."""
    history = document.get("gate", {}).get("history") or {}
    if history.get("error"):
        return f"history: NOT RECORDED in {history.get('file')}: {history['error']}"
    if history.get("recorded"):
        return f"history: recorded in {history.get('file')}"
    return None


def _misses(regressions: Sequence[dict], failures: Sequence[dict], stream) -> None:
    for r in regressions:
        point = "" if r["point"] == 0 else f" [point {r['point']}]"
        print(f"REGRESSED {r['experiment']} {r['metric']}{point} seed {r['seed']}: "
              f"{r['reason']}", file=stream)
    for f in failures:
        print(f"REQUIRED {f['outcome'].upper()} {f['experiment']} {f['figure']}:{f['metric']}: "
              f"{f['reason']}", file=stream)


def print_summary(outcomes: Sequence[Outcome], figures: FigureTable, *, plain: bool,
                  document: dict, regressions: Sequence[dict], failures: Sequence[dict],
                  exit_code: int, run_dir, baseline: dict | None = None,
                  stream=None, verbosity: int = NORMAL) -> None:
    """The verdict table, the fidelity score, the required verdicts, regressions, the history
    and the gate (``verbosity`` QUIET: the misses, the history problem and the gate only)."""
    stream = stream or sys.stdout
    if verbosity > QUIET:
        header = ("figure", "experiment", "metric", "measured", "expected", "provenance",
                  "seeds", "required", "verdict", "reason")
        _table(summary_rows(outcomes), header, plain, stream)
        seeds = document["seeds"]
        print(f"seeds: {', '.join(map(str, seeds))} (a criterion passes only at every seed; "
              f"k/n = seeds passed)", file=stream)
        print("fidelity score (how close the twin is to the 2005 rig):", file=stream)
        for line in fidelity_lines(document):
            print(line, file=stream)
        missing = _uncovered(outcomes, figures)
        if missing:
            print("figures without an experiment in this run: " + ", ".join(missing),
                  file=stream)
        print(baseline_line(baseline), file=stream)
    _misses(regressions, failures, stream)
    traces = trace_lines(document)
    for line in traces if verbosity > QUIET else traces[:-1]:
        print(line, file=stream)
    recorded = history_line(document)
    if recorded and (verbosity > QUIET or "NOT RECORDED" in recorded):
        print(recorded, file=stream)
    gate = "PASS" if exit_code == 0 else "FAIL"
    not_recorded = ", the run was not recorded" if "NOT RECORDED" in (recorded or "") else ""
    left = len(document.get("gate", {}).get("trace_regressions") or [])
    print(f"gate: {gate} (exit {exit_code}): {len(failures)} required verdicts counted, "
          f"{len(regressions)} regressions, {left} traces out of their tubes{not_recorded}; "
          f"results in {run_dir}", file=stream)
