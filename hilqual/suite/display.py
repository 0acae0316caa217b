"""What a person reads: progress while the suite runs and the summary at the end.

On a terminal (and not under CI) a rich progress bar, and the rich verdict table when the
terminal is wide enough for it (:data:`RICH_TABLE_WIDTH`); otherwise plain lines, one per
finished task and a row (and its reason) per verdict, so CI logs stay readable.  The summary's first lines
say what was run, on which rig, the gate, and whether the run is the approved state (its
verdicts compared with ``reference_data/approved/`` as ``hilqual approve RUN --check`` does);
then the verdicts (the reason of every fail and error, long names wrapped, not cut; plain
output grouped by experiment), the fidelity score by provenance, the baseline, the history
and the gate.  Every line fits the terminal, or 100 columns in a file or a pipe.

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
from pathlib import Path
from typing import Sequence

from hilqual.qualify.figures import FigureTable
from hilqual.qualify.text import expected_text, format_value
from hilqual.suite.screen import plain_table, screen_width, wrap
from hilqual.suite.verdicts import HEALTH_FIGURE, Outcome

__all__ = ["Progress", "summary_rows", "print_summary", "fidelity_lines", "baseline_line",
           "history_line", "trace_lines", "headline", "approved_line", "QUIET", "NORMAL",
           "VERBOSE"]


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
            print(wrap(text), file=self.stream, flush=True)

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
            print(wrap(f"[{done}/{total}] {label}: {state} ({result.wall_s:.2f} s)"),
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
    """``kind: F1, F2`` per kind of the figures no experiment of the run covers."""
    covered = {v.figure for o in outcomes for v in o.verdicts} | {HEALTH_FIGURE}
    kinds: dict[str, list[str]] = {}
    for f in figures:
        if f not in covered:
            kinds.setdefault(figures[f].kind, []).append(f)
    return [f"{kind} {', '.join(names)}" for kind, names in kinds.items()]


def _plain_table(rows: list[tuple], header: tuple, stream, width: int) -> None:
    """Grouped by experiment (its id on a line of its own), the reason of a miss wrapped on
    the lines below its row ("as above" when the row before said it): every line fits
    ``width``."""
    columns = (0, 2, 3, 4, 5, 6, 7, 8)  # all but the experiment and the reason
    names = {"required": "req."}  # its cells say "yes": the metric gets the room
    blocks = plain_table([tuple(names.get(header[i], header[i]) for i in columns)] +
                         [tuple(r[i] for i in columns) for r in rows], width,
                         flexible=(1, 3))  # the metric and the expected band wrap first
    print("\n".join(blocks[0]), file=stream)
    experiment = said = None
    for row, block in zip(rows, blocks[1:]):
        if row[1] != experiment:
            experiment, said = row[1], None
            print(f"-- {experiment}", file=stream)
        print("\n".join(block), file=stream)
        if row[-1]:
            reason = "as above" if row[-1] == said else row[-1]
            print(wrap(f"      reason: {reason}", width, indent="      "), file=stream)
            said = row[-1]


#: the narrowest terminal that gets the rich table (ten columns, the reasons beside): on a
#: narrower one its cells would fold to a few characters a line, so it gets the plain layout
RICH_TABLE_WIDTH = 160


def _table(rows: list[tuple], header: tuple, plain: bool, stream) -> None:
    if plain or screen_width() < RICH_TABLE_WIDTH:
        _plain_table(rows, header, stream, screen_width())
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


def _misses(regressions: Sequence[dict], failures: Sequence[dict], say) -> None:
    for r in regressions:
        point = "" if r["point"] == 0 else f" [point {r['point']}]"
        say(f"REGRESSED {r['experiment']} {r['metric']}{point} seed {r['seed']}: {r['reason']}")
    for f in failures:
        say(f"REQUIRED {f['outcome'].upper()} {f['experiment']} {f['figure']}:{f['metric']}: "
            f"{f['reason']}")


def _catalogue_text(document: dict) -> str:
    from hilqual.paths import DEFAULT_CATALOGUE

    catalogue = document.get("catalogue", {})
    folder = str(catalogue.get("directory", "?"))
    where = ("the bundled catalogue (experiments/)" if folder == str(DEFAULT_CATALOGUE)
             else f"the catalogue {folder}")
    chosen = catalogue.get("experiments") or []
    selection = f" selected by {catalogue['selection']!r}" if catalogue.get("selection") else ""
    return (f"{len(chosen)} experiment{'s' if len(chosen) != 1 else ''}{selection} of {where}"
            + (" (a partial run)" if catalogue.get("partial") else ""))


def _short(path) -> str:
    """``path`` from the repository's folder when it is inside it."""
    from hilqual.paths import REFERENCE_DATA

    try:
        return str(Path(path).relative_to(REFERENCE_DATA.parent))
    except ValueError:
        return str(path)


def approved_line(approved, run_dir) -> str | None:
    """Whether the run is the approved state: ``approved`` is (approved file, differences)
    from :func:`hilqual.suite.approve.compare_with_approved`, or None (not compared)."""
    if approved is None:
        return None
    path, problems = approved
    path = _short(path)
    if not problems:
        return (f"approved state: every verdict matches {path}: this run is the approved "
                "state (a required verdict failing here is known and approved, not a "
                f"regression; as `hilqual approve {run_dir} --check` says)")
    if problems[0].startswith("the approved verdicts are for other"):
        return f"approved state: not compared ({problems[0].split(' (')[0]} in {path})"
    return (f"approved state: DIFFERENT from {path} in {len(problems)} verdict(s) or "
            f"metric(s) (`hilqual approve {run_dir} --check` lists them)")


def headline(document: dict, exit_code: int, failures: Sequence[dict],
             regressions: Sequence[dict], approved=None, run_dir=None) -> list[str]:
    """The summary's first lines: what was run on which rig, the gate, the approved state."""
    rig = document.get("rig", {})
    seeds = ", ".join(map(str, document.get("seeds", ())))
    left = len(document.get("gate", {}).get("trace_regressions") or [])
    counts: dict[str, set] = {}
    for f in failures:
        counts.setdefault(f["figure"], set()).add(f["experiment"])
    figures = [name if len(ids) == 1 else f"{name} (in {len(ids)} experiments)"
               for name, ids in counts.items()]
    lines = [f"ran {_catalogue_text(document)} at seed(s) {seeds} on {rig.get('name', '?')} "
             f"({rig.get('description') or rig.get('adapter', '')})",
             f"gate: {'PASS' if exit_code == 0 else 'FAIL'} (exit {exit_code}): "
             f"{len(failures)} required verdict(s) fail or err"
             + (f": {', '.join(figures)}" if figures else "")
             + f"; {len(regressions)} regression(s)"
             + (f"; {left} trace(s) out of their tubes" if left else "")
             + ("; the reasons are at the end" if failures or regressions or left else "")]
    state = approved_line(approved, run_dir)
    return lines + ([state] if state else [])


def _experiment_errors(document: dict, rows: list[tuple], say) -> None:
    """An experiment that erred where no row of the table says why (its verdicts were made
    from what it measured before the error)."""
    reasons = " ".join(str(r[-1]) for r in rows)
    for exp in document.get("experiments", []):
        error = exp.get("error")
        if exp.get("status") == "error" and error and error not in reasons:
            say(f"ERROR {exp.get('id')}: {error}")


def print_summary(outcomes: Sequence[Outcome], figures: FigureTable, *, plain: bool,
                  document: dict, regressions: Sequence[dict], failures: Sequence[dict],
                  exit_code: int, run_dir, baseline: dict | None = None,
                  stream=None, verbosity: int = NORMAL, approved=None) -> None:
    """The headline, the verdict table, the fidelity score, the required verdicts,
    regressions, the history and the gate (``verbosity`` QUIET: the misses, the history
    problem and the gate only), every line fitting the screen (:mod:`hilqual.suite.screen`)."""
    stream = stream or sys.stdout
    width = screen_width()

    def say(text: str) -> None:
        print(wrap(text, width), file=stream)

    if verbosity > QUIET:
        for line in headline(document, exit_code, failures, regressions, approved, run_dir):
            say(line)
        header = ("figure", "experiment", "metric", "measured", "expected", "provenance",
                  "seeds", "required", "verdict", "reason")
        rows = summary_rows(outcomes)
        _table(rows, header, plain, stream)
        _experiment_errors(document, rows, say)
        say(f"seeds: {', '.join(map(str, document['seeds']))} (a criterion passes only at "
            "every seed; k/n = seeds passed)")
        say("fidelity score (how close the twin is to the 2005 rig):")
        for line in fidelity_lines(document):
            say(line)
        missing = _uncovered(outcomes, figures)
        if missing:
            say("figures without an experiment in this run: " + "; ".join(missing))
        say(baseline_line(baseline))
    _misses(regressions, failures, say)
    traces = trace_lines(document)
    for line in traces if verbosity > QUIET else traces[:-1]:
        say(line)
    recorded = history_line(document)
    if recorded and (verbosity > QUIET or "NOT RECORDED" in recorded):
        say(recorded)
    gate = "PASS" if exit_code == 0 else "FAIL"
    not_recorded = ", the run was not recorded" if "NOT RECORDED" in (recorded or "") else ""
    left = len(document.get("gate", {}).get("trace_regressions") or [])
    say(f"gate: {gate} (exit {exit_code}): {len(failures)} required verdicts counted, "
        f"{len(regressions)} regressions, {left} traces out of their tubes{not_recorded}; "
        f"results in {run_dir}")
