"""The typed results of a run: results.json, schema 3 (docs/RESULTS.md), each fact once.

What follows from stored facts is a property, not a field: the run's first seed
(:attr:`Results.seed`), the counts of :attr:`Results.summary` and :attr:`Results.fidelity`,
the gate's exit code, its required and counted verdicts, the trace regressions and their
counts, a metric's first-seed value, a criterion's first-seed measurement and its
``passed_seeds``, an experiment's first trace.  A value that is not a number (NaN, inf) is
written ``null`` and its metric says why (``reason``).

Every model whose writer is hilqual forbids unknown keys (``extra="forbid"``); the free-form
parts written by other modules (the linear analysis, the reference comparisons, the trace
comparison entries, the health checks) are plain JSON objects.
"""

from __future__ import annotations

from typing import Any, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["SCHEMA", "HEALTH_FIGURE", "Results", "Experiment", "Metric", "Criterion",
           "SeedVerdict", "Health", "Gate", "Required", "Regression", "Baseline", "History",
           "TraceBaseline", "TraceCounts", "Rig", "Catalogue", "Citation", "Summary",
           "Counts", "FrequencyResponse"]

SCHEMA = 3
#: the figure of the whole-record health verdict (one per experiment)
HEALTH_FIGURE = "H1"

Number = Optional[float]
#: a metric's value at one seed: a number, or one per sweep point
SeedValue = Union[Number, list[Number]]
OUTCOMES = ("fail", "error", "xpass")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class Counts(_Model):
    """Verdict counts."""

    pass_: int = Field(0, alias="pass")
    fail: int = 0
    error: int = 0

    model_config = ConfigDict(extra="forbid", populate_by_name=True)


class Summary(_Model):
    """What the summary line says: criterion and experiment counts (derived)."""

    criteria: Counts
    experiments: Counts


class SeedVerdict(_Model):
    """A criterion at one seed."""

    seed: int
    measured: SeedValue = None
    verdict: Literal["pass", "fail", "error"]
    reason: str = ""
    margin: Number = None


class Criterion(_Model):
    """One criterion of an experiment over every seed of the run."""

    figure: str
    metric: str
    kind: Literal["fidelity", "requirement", "user"]
    provenance: Literal["predicted", "fitted", "configuration", "user"]
    fitted_by: list[str] = []
    required: bool
    outcome: Literal["pass", "fail", "error", "xfail", "xpass"]
    expected: Any = None
    verdict: Literal["pass", "fail", "error"]
    reason: str = ""
    margin: Number = None
    seeds: list[SeedVerdict]

    @property
    def counted(self) -> bool:
        """Fails the gate: required and failed, erred or passed unexpectedly."""
        return self.required and self.outcome in OUTCOMES

    @property
    def measured(self) -> SeedValue:
        """The value at the run's first seed."""
        return self.seeds[0].measured if self.seeds else None

    @property
    def passed_seeds(self) -> str:
        return f"{sum(s.verdict == 'pass' for s in self.seeds)}/{len(self.seeds)}"


class HealthRun(_Model):
    seed: int
    point: int
    verdict: Literal["pass", "fail", "error"]


class Health(_Model):
    """H1 of one experiment over its runs; ``problems`` and ``decay`` as the checks wrote
    them (docs/RESULTS.md)."""

    verdict: Literal["pass", "fail", "error"]
    outcome: Literal["pass", "fail", "error", "xfail", "xpass"]
    reason: str = ""
    problems: list[dict[str, Any]] = []
    seeds: list[HealthRun] = []
    decay: list[dict[str, Any]] = []
    quiet_traces: list[str] = []

    @property
    def counted(self) -> bool:
        return self.outcome in OUTCOMES

    @property
    def passed_seeds(self) -> str:
        return f"{sum(r.verdict == 'pass' for r in self.seeds)}/{len(self.seeds)}"


class Metric(_Model):
    """One metric of an experiment: its value at each seed, and how it was measured."""

    unit: str = ""
    kind: str
    input: Optional[str] = None
    output: Optional[str] = None
    window: Optional[list[Number]] = None
    options: dict[str, Any] = {}
    #: the options as the metric used them: SI values, defaults filled in (its kind's options
    #: model, :mod:`hilqual.qualify.options`); null in a run upgraded from schema 2
    settings: Optional[dict[str, Any]] = None
    per_seed: list[SeedValue] = []
    reason: Optional[str] = None
    note: Optional[str] = None

    @property
    def value(self) -> SeedValue:
        """The value at the run's first seed (a list over the points of a sweep)."""
        return self.per_seed[0] if self.per_seed else None


class FrequencyResponse(_Model):
    metric: str
    input: Optional[str] = None
    output: Optional[str] = None
    file: Optional[str] = None


class Experiment(_Model):
    """One experiment of the run."""

    id: str
    title: str = ""
    figures: list[str] = []
    status: Literal["pass", "fail", "error"]
    error: Optional[str] = None
    wall_s: Number = None
    expected_unfit: Optional[str] = None
    health: Health
    metrics: dict[str, Metric] = {}
    criteria: list[Criterion] = []
    #: the first seed's trace files: one, or one per sweep point (null: that point wrote none)
    traces: list[Optional[str]] = []
    frequency_responses: list[FrequencyResponse] = []
    sweep: Optional[dict[str, list[Any]]] = None
    trace_baseline: Optional[dict[str, Any]] = None
    trace_comparisons: list[dict[str, Any]] = []
    linear_analysis: Optional[dict[str, Any]] = None
    #: notes the report shows under the experiment (hilqual writes none)
    notes: Optional[str] = None

    @property
    def trace(self) -> Optional[str]:
        """The first trace (the first sweep point's of a sweep)."""
        return self.traces[0] if self.traces else None

    def criterion_rows(self) -> list["Required"]:
        """This experiment's required verdicts: its required criteria, then H1."""
        rows = [Required(experiment=self.id, figure=c.figure, metric=c.metric,
                         outcome=c.outcome, counted=c.counted, measured=c.measured,
                         expected=c.expected, passed_seeds=c.passed_seeds, reason=c.reason)
                for c in self.criteria if c.required]
        h = self.health
        rows.append(Required(experiment=self.id, figure=HEALTH_FIGURE,
                             metric="whole_record_health", outcome=h.outcome,
                             counted=h.counted, measured=None,
                             expected={"health": "all hold"}, passed_seeds=h.passed_seeds,
                             reason=h.reason))
        return rows


class Required(_Model):
    """A verdict the gate depends on (derived from the experiments, never stored)."""

    experiment: str
    figure: str
    metric: str
    outcome: str
    counted: bool
    measured: SeedValue = None
    expected: Any = None
    passed_seeds: str
    reason: str = ""


class Regression(_Model):
    experiment: str
    point: int
    seed: int
    metric: str
    baseline: Number = None
    current: Number = None
    allowed: Any = None
    direction: Optional[str] = None
    reason: str = ""


class Baseline(_Model):
    run_id: str
    started_at: Optional[str] = None
    source: Literal["history", "file", "approved"]


class History(_Model):
    file: Optional[str] = None
    recorded: bool = False
    error: Optional[str] = None


class TraceBaseline(_Model):
    """The approved traces compared with (None: not compared)."""

    folder: Optional[str] = None


class TraceCounts(_Model):
    compared: int
    left_tube: int
    not_compared: int


class Gate(_Model):
    """The run's verdict; what it counts follows from the experiments (:class:`Results`)."""

    verdict: Literal["pass", "fail"]
    strict: bool = False
    regressions: list[Regression] = []
    baseline: Optional[Baseline] = None
    trace_baseline: TraceBaseline = TraceBaseline()
    history: Optional[History] = None

    @property
    def exit_code(self) -> int:
        return 0 if self.verdict == "pass" else 1

    def fail(self) -> None:
        self.verdict = "fail"


class Rig(_Model):
    name: str
    sha256: Optional[str] = None
    file: Optional[str] = None
    file_sha256: Optional[str] = None
    overrides: dict[str, Any] = {}
    adapter: Optional[str] = None
    description: str = ""
    parameters: list[dict[str, Any]] = []
    traces: Optional[Any] = None


class Catalogue(_Model):
    directory: Optional[str] = None
    sha256: Optional[str] = None
    figures: Optional[str] = None
    partial: bool = False
    selection: Optional[str] = None
    experiments: list[str] = []
    overrides: dict[str, Any] = {}


class Citation(_Model):
    key: str
    text: str


class Results(_Model):
    """The whole results.json document of a run (schema 3)."""

    schema_: Literal[3] = Field(SCHEMA, alias="schema")
    hilqual_version: str
    git_commit: Optional[str] = None
    run_id: str
    started_at: str
    finished_at: Optional[str] = None
    seeds: list[int]
    rig: Rig
    catalogue: Catalogue
    gate: Gate
    citations: list[Citation] = []
    reference_features: list[dict[str, Any]] = []
    reference_comparisons: Optional[list[dict[str, Any]]] = None
    experiments: list[Experiment]
    #: the run's wall time [s] (hilqual writes none: the report sums the experiments')
    wall_s: Number = None

    model_config = ConfigDict(extra="forbid", validate_assignment=True, populate_by_name=True)

    @property
    def seed(self) -> int:
        """The run's first seed offset: the seed of every experiment's stored trace."""
        return self.seeds[0]

    def experiment(self, experiment_id: str) -> Experiment | None:
        return next((e for e in self.experiments if e.id == experiment_id), None)

    @property
    def required(self) -> list[Required]:
        """Every verdict the gate depends on, experiment by experiment."""
        return [row for e in self.experiments for row in e.criterion_rows()]

    @property
    def counted(self) -> list[Required]:
        """The required verdicts that fail the gate."""
        return [row for row in self.required if row.counted]

    @property
    def trace_regressions(self) -> list[dict[str, Any]]:
        """Every trace signal that left its tube (each fails the gate)."""
        return [{"experiment": e.id, **c} for e in self.experiments
                for c in e.trace_comparisons if c.get("status") == "fail"]

    @property
    def trace_counts(self) -> TraceCounts:
        statuses = [c.get("status") for e in self.experiments for c in e.trace_comparisons]
        return TraceCounts(compared=sum(s in ("pass", "fail") for s in statuses),
                           left_tube=statuses.count("fail"),
                           not_compared=statuses.count("not compared"))

    @property
    def summary(self) -> Summary:
        verdicts = [c.verdict for e in self.experiments for c in e.criteria]
        statuses = [e.status for e in self.experiments]
        return Summary(criteria=Counts(**{k: verdicts.count(k) for k in ("pass", "fail", "error")}),
                       experiments=Counts(**{k: statuses.count(k)
                                             for k in ("pass", "fail", "error")}))

    @property
    def fidelity(self) -> dict[str, Counts]:
        """Fidelity and user criterion counts by provenance (requirements gate apart)."""
        score = {k: {"pass": 0, "fail": 0, "error": 0}
                 for k in ("predicted", "fitted", "configuration", "user")}
        for e in self.experiments:
            for c in e.criteria:
                if c.kind != "requirement":
                    score[c.provenance][c.verdict] += 1
        return {k: Counts(**v) for k, v in score.items()}

    def document(self) -> dict[str, Any]:
        """The JSON object written to results.json."""
        return self.model_dump(mode="json", by_alias=True, exclude_none=False)
