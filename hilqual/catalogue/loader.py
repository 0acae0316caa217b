"""Loading and validating the catalogue: ``experiments/*.toml`` → frozen :class:`Experiment` s.

Every problem is a :class:`~hilqual.errors.CatalogueError` whose message names the file,
the experiment id and the dotted key, and shows an example of a valid entry, so the command
line can exit 2 before anything runs.  Checks beyond the schema: the figures exist in
``reference_data/thesis/figures.toml`` and have a check on each criterion's metric, a
narrowed band lies inside the figure's band, the rig exists, sweep keys exist and their
values have the dimension of the value they replace, ids are unique across files.
"""

from __future__ import annotations

import copy
import fnmatch
import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Mapping

from pydantic import ValidationError

from hilqual.catalogue.index import catalogue_files, fail, read_toml
from hilqual.catalogue.schema import SECTION_EXAMPLES, Experiment, consistency_problems
from hilqual.catalogue.signals import SIGNAL_EXAMPLES, catalogue_error_from_validation
from hilqual.qualify.criteria import Approx, AtLeast, AtMost, Between, Trend
from hilqual.qualify.figures import Check, FigureTable, load_figures
from hilqual.units import parse_any_quantity
from hilqual.paths import RIGS_DIR

__all__ = [
    "RIGS_DIR",
    "Catalogue",
    "ResolvedCriterion",
    "UserCheck",
    "load_catalogue",
    "load_experiment",
    "experiment_from_data",
    "resolve_rig",
    "resolve_criteria",
    "sweep_points",
    "apply_overrides",
]

#: Where rig names resolve: ``rig = "gatech-2005"`` → ``reference_data/rigs/gatech-2005.toml``.


def _example_for_key(key: str | None) -> str | None:
    if not key:
        return None
    top = key.split(".")[0].split("[")[0]
    return SECTION_EXAMPLES.get(top)


def apply_overrides(data: dict, overrides: Mapping[str, Any] | None) -> dict:
    """A copy of raw experiment data with dotted keys replaced (``--set``, sweep points).

    Keys under ``rig.`` are left out: they address the rig file, not the experiment.
    """
    data = copy.deepcopy(data)
    _set_overrides(data, overrides)
    return data


def _set_overrides(data: dict, overrides: Mapping[str, Any] | None) -> None:
    """:func:`apply_overrides` in place."""
    for dotted, value in (overrides or {}).items():
        parts = dotted.split(".")
        if parts[0] == "rig" and len(parts) > 1:
            continue
        table = data
        for part in parts[:-1]:
            table = table.setdefault(part, {})
            if not isinstance(table, dict):
                raise ValueError(f"{dotted!r}: {part!r} is not a table")
        table[parts[-1]] = value


def _lookup(data: dict, dotted: str) -> Any:
    value: Any = data
    for part in dotted.split("."):
        if not isinstance(value, dict) or part not in value:
            raise KeyError(dotted)
        value = value[part]
    return value


def _dimension(value: Any) -> str:
    return parse_any_quantity(value)[1]


def _check_sweep(data: dict, path: Path, exp_id: str) -> None:
    for key, values in (data.get("sweep") or {}).items():
        if key.startswith("rig."):
            continue  # checked by the rig loader against the rig file
        try:
            base = _lookup(data, key)
        except KeyError:
            raise fail(f"sweep key {key!r} names no value of this experiment (rig keys "
                        "start with 'rig.')", path, exp_id, f"sweep.{key}",
                        SECTION_EXAMPLES["sweep"]) from None
        for value in values:
            try:
                same = _dimension(value) == _dimension(base)
            except (ValueError, TypeError) as exc:
                raise fail(str(exc), path, exp_id, f"sweep.{key}",
                            SECTION_EXAMPLES["sweep"]) from None
            if not same:
                raise fail(f"sweep value {value!r} has not the dimension of {base!r}", path,
                            exp_id, f"sweep.{key}", SECTION_EXAMPLES["sweep"])


def resolve_rig(rig: str, experiment_file: Path, rigs_dir: Path | None = None) -> Path:
    """A rig name (``reference_data/rigs/<name>.toml``) or a path → an existing file.

    Raises KeyError when neither exists.
    """
    rigs_dir = RIGS_DIR if rigs_dir is None else Path(rigs_dir)
    named = rigs_dir / f"{rig}.toml"
    if named.is_file():
        return named
    candidate = Path(rig)
    if not candidate.is_absolute():
        candidate = Path(experiment_file).parent / candidate
    if candidate.is_file():
        return candidate
    raise KeyError(rig)


@dataclass(frozen=True)
class UserCheck:
    """The check of a user's own criterion (``[[criteria]]`` with ``name``, no figure): its
    band, written in the experiment; no sweep point and no regression rule (the regression
    check compares only metrics with a figure check's rule)."""

    metric: str
    band: Any
    reason: str
    regression: None = None
    at: None = None

    @property
    def unit(self) -> str:
        from hilqual.units import metric_unit

        return metric_unit(self.metric)

    def expected(self) -> dict:
        return self.band.expected()


@dataclass(frozen=True)
class ResolvedCriterion:
    """A criterion with its figure's check (or a :class:`UserCheck`; ``figure`` is then the
    criterion's name and ``kind`` is ``user``): what the runner evaluates into a Verdict."""

    figure: str
    metric: str
    kind: str
    check: Check | UserCheck
    band: Any

    @property
    def unit(self) -> str:
        return self.check.unit


def _interval(band) -> tuple[float, float] | None:
    if isinstance(band, (Approx, Between, AtLeast, AtMost)):
        return band.interval()
    return None


def resolve_criteria(experiment: Experiment, figures: FigureTable) -> tuple[ResolvedCriterion, ...]:
    """Each criterion × each check of its figure on its metric, narrowed bands applied.

    Raises ValueError (message, index) problems through :func:`load_experiment`.
    """
    resolved = []
    for n, criterion in enumerate(experiment.criteria):
        if criterion.is_user:
            reason = criterion.reason or f"the user's own criterion ({experiment.id})"
            resolved.append(ResolvedCriterion(criterion.name, criterion.metric, "user",
                                              UserCheck(criterion.metric, criterion.band,
                                                        reason), criterion.band))
            continue
        row = figures[criterion.figure]
        checks = row.checks_for(criterion.metric)
        if not checks:
            names = sorted({c.metric for c in row.check}) or ["none: a context row"]
            raise _CriterionProblem(n, "metric", f"figure {row.id} has no check on "
                                    f"{criterion.metric!r} (its checks: {names})")
        for check in checks:
            band = check.band if criterion.band is None else criterion.band
            if criterion.band is not None:
                _check_narrower(n, criterion.band, check.band)
            resolved.append(ResolvedCriterion(row.id, criterion.metric, row.kind, check, band))
    return tuple(resolved)


class _CriterionProblem(ValueError):
    def __init__(self, index: int, key: str, problem: str):
        super().__init__(problem)
        self.key = f"criteria[{index}].{key}"


def _check_narrower(index: int, narrowed, original) -> None:
    inner, outer = _interval(narrowed), _interval(original)
    if inner is None or outer is None or isinstance(original, Trend):
        raise _CriterionProblem(index, "band", "only an interval band (approx, between, "
                                "at_least, at_most) can be narrowed")
    if inner[0] < outer[0] or inner[1] > outer[1]:
        raise _CriterionProblem(index, "band", f"band {list(inner)} is wider than the "
                                f"figure's {list(outer)}: an experiment may narrow a band, "
                                "never widen it")


def _validate(data: dict, path: Path) -> Experiment:
    exp_id = data.get("id") if isinstance(data.get("id"), str) else None
    try:
        return Experiment.model_validate(data)
    except ValidationError as exc:
        loc = exc.errors()[0]["loc"]
        top = str(loc[0]) if loc else None
        example = SECTION_EXAMPLES.get(top)
        if example is None and len(loc) == 1:
            example = "the top-level keys are " + ", ".join(Experiment.model_fields)
        if any(str(p).startswith("kind=") for p in loc) or (loc and loc[-1] == "reference"):
            example = _signal_example(data, loc) or example
        raise catalogue_error_from_validation(exc, file=str(path), experiment=exp_id,
                                              example=example or "",
                                              known_keys=_known_keys) from None


def _known_keys(loc: tuple) -> list[str]:
    """The keys of the schema section at ``loc`` (``()``: the top level), [] when the section
    is not a plain model (a port's or a signal's union: their examples say it)."""
    import typing

    from pydantic import BaseModel

    model: Any = Experiment
    for part in loc:
        field = model.model_fields.get(str(part))
        if field is None:
            return []
        options = typing.get_args(field.annotation) or (field.annotation,)
        model = next((o for o in options if isinstance(o, type) and issubclass(o, BaseModel)),
                     None)
        if model is None:
            return []
    return list(model.model_fields)


def _signal_example(data: dict, loc: tuple) -> str | None:
    kinds = [str(p).split("=", 1)[1] for p in loc if str(p).startswith("kind=")]
    if kinds and kinds[-1] in SIGNAL_EXAMPLES:
        return SIGNAL_EXAMPLES[kinds[-1]]
    return SIGNAL_EXAMPLES["hold"]


def _check_consistency(exp: Experiment, path: Path) -> None:
    for key, problem in consistency_problems(exp):
        raise fail(problem, path, exp.id, key, _example_for_key(key))


def _cross_check(exp: Experiment, data: dict, path: Path, figures: FigureTable,
                 rigs_dir: Path | None) -> Experiment:
    # what ExperimentVariants reuses of the nominal reads only id, figures, criteria and rig
    _check_consistency(exp, path)
    for n, figure in enumerate(exp.figures):
        if figure not in figures:
            raise fail(f"figure {figure!r} is not in {figures.source}", path, exp.id,
                        f"figures[{n}]", SECTION_EXAMPLES["figures"])
    try:
        resolve_criteria(exp, figures)
    except _CriterionProblem as problem:
        raise fail(str(problem), path, exp.id, problem.key,
                    SECTION_EXAMPLES["criteria"]) from None
    _check_sweep(data, path, exp.id)
    try:
        rig_path = resolve_rig(exp.rig, path, rigs_dir)
    except KeyError:
        where = RIGS_DIR if rigs_dir is None else rigs_dir
        raise fail(f"unknown rig {exp.rig!r}: no {exp.rig}.toml in {where} and no such "
                    "file", path, exp.id, "rig", SECTION_EXAMPLES["rig"]) from None
    exp._source = Path(path)
    exp._rig_path = rig_path
    return exp


def load_experiment(path: str | Path, *, figures: FigureTable | None = None,
                    rigs_dir: str | Path | None = None,
                    overrides: Mapping[str, Any] | None = None) -> Experiment:
    """Load, validate and cross-check one experiment file.

    Parameters
    ----------
    path : path of the TOML file.
    figures : the reference figures (default: :func:`~hilqual.qualify.figures.load_figures`).
    rigs_dir : where rig names resolve (default ``reference_data/rigs``).
    overrides : dotted key → raw value replacing the file's (``--set``, a sweep point).

    Raises
    ------
    CatalogueError
        Naming the file, the experiment id and the key.
    """
    return experiment_from_data(read_toml(Path(path)), path, figures=figures,
                                rigs_dir=rigs_dir, overrides=overrides)


def experiment_from_data(data: dict, path: str | Path, *, figures: FigureTable | None = None,
                         rigs_dir: str | Path | None = None,
                         overrides: Mapping[str, Any] | None = None) -> Experiment:
    """:func:`load_experiment` of the TOML ``data`` already read from ``path`` (a sweep reads
    its experiment file once and builds each sample's experiment from it; ``data`` is not
    modified).

    Raises
    ------
    CatalogueError
        Naming the file, the experiment id and the key.
    """
    path = Path(path)
    figures = load_figures() if figures is None else figures
    try:
        data = apply_overrides(data, overrides)
    except ValueError as exc:
        raise fail(str(exc), path, data.get("id"), None) from None
    exp = _validate(data, path)
    return _cross_check(exp, data, path, figures, None if rigs_dir is None else Path(rigs_dir))


@dataclass(frozen=True)
class Catalogue:
    """The validated experiments of a catalogue directory, in file-name order."""

    experiments: tuple[Experiment, ...]
    directory: Path

    def __iter__(self) -> Iterator[Experiment]:
        return iter(self.experiments)

    def __len__(self) -> int:
        return len(self.experiments)

    def ids(self) -> tuple[str, ...]:
        return tuple(e.id for e in self.experiments)

    def get(self, experiment_id: str) -> Experiment:
        for experiment in self.experiments:
            if experiment.id == experiment_id:
                return experiment
        raise KeyError(experiment_id)

    def select(self, pattern: str | None) -> tuple[Experiment, ...]:
        """Experiments whose id contains ``pattern`` or matches it as a glob (``-k``)."""
        if not pattern:
            return self.experiments
        return tuple(e for e in self.experiments
                     if pattern in e.id or fnmatch.fnmatchcase(e.id, pattern))


def load_catalogue(directory: str | Path, *, figures: FigureTable | None = None,
                   rigs_dir: str | Path | None = None) -> Catalogue:
    """Load every ``*.toml`` of ``directory`` (not recursive; README files are ignored).

    Raises
    ------
    CatalogueError
        The first bad file (see :func:`load_experiment`), a duplicate id across files
        (both files named), or an empty catalogue.
    """
    directory = Path(directory)
    files = catalogue_files(directory)
    figures = load_figures() if figures is None else figures
    seen: dict[str, Path] = {}
    experiments = []
    for path in files:
        experiment = load_experiment(path, figures=figures, rigs_dir=rigs_dir)
        if experiment.id in seen:
            raise fail(f"duplicate id: also defined in {seen[experiment.id]}", path,
                        experiment.id, "id")
        seen[experiment.id] = path
        experiments.append(experiment)
    return Catalogue(tuple(experiments), directory)


def sweep_points(experiment: Experiment) -> tuple[dict[str, Any], ...]:
    """Every combination of the sweep (cartesian product, file order); ``({},)`` if none.

    Each point maps dotted keys to raw values; pass it as ``overrides`` to
    :func:`load_experiment` (``rig.`` keys go to the rig).
    """
    if not experiment.sweep:
        return ({},)
    keys = list(experiment.sweep)
    return tuple(dict(zip(keys, combo))
                 for combo in itertools.product(*(experiment.sweep[k] for k in keys)))
