"""Input checks of a run made before anything runs or is written (exit 2, nothing written).

- the rigs: every rig the tasks run on loads (a sweep point's ``rig.`` values too);
- ``--set`` keys: a key under a rig section (``hose.length``) that the rig does not have is
  the rig's problem, named with the rig file, a "did you mean" and the keys of that section;
  a key that is neither an experiment value nor a rig parameter says both where to look.
- the output folder (``--out``): must be a folder or creatable, and the sub-folders a run
  writes into (``traces/``) must not be symbolic links placed there before.
- the history (``--history``): an existing file must be a history of this schema, a missing
  one creatable (:func:`hilqual.store.database_problem`, read-only).
- the baseline (``--baseline``): a readable results.json of schema 3 or 2.
- the seeds (``--seeds``, ``--seed``): distinct, non-negative, at most
  :data:`hilqual.limits.MAX_SEED`, and at most :data:`hilqual.limits.MAX_SEEDS` of them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from hilqual.errors import InputError, RigFileError, did_you_mean
from hilqual.limits import MAX_SEEDS, check_count, check_seed

__all__ = ["check_rig_keys", "check_experiment_keys", "check_rigs", "check_out_folder",
           "check_history", "read_baseline", "parse_seeds", "RUN_SUBFOLDERS", "DEFAULT_SEEDS"]

#: Folders a run creates inside its run folder.
RUN_SUBFOLDERS = ("traces",)
#: The seeds of a run unless ``--seeds`` says otherwise.
DEFAULT_SEEDS = (0, 1, 2)


def _rig_keys(rig_file: str | Path | None = None) -> dict[str, tuple[str, ...]]:
    """section -> keys a ``--set`` may name on ``rig_file``: the twin's schema, and the keys its
    rig type adds (a servo-valve rig file's own sections; its bench -- valve, hoses, oil,
    sensors -- is the twin's)."""
    from hilqual.adapters.select import rig_type_of
    from hilqual.rig.params import RIG_SCHEMA

    keys = {section: tuple(names) for section, names in RIG_SCHEMA.items()}
    own = rig_type_of(rig_file).set_keys
    for section, names in (own() if own else {}).items():
        keys[section] = tuple(dict.fromkeys((*keys.get(section, ()), *names)))
    return keys


def _close(word: str, choices, cutoff: float = 0.5) -> str | None:
    from difflib import get_close_matches

    found = get_close_matches(word, list(choices), n=1, cutoff=cutoff)
    return found[0] if found else None


def _guess(word: str, choices, cutoff: float = 0.5) -> str:
    hint = did_you_mean(word, choices, cutoff=cutoff)
    return hint + " " if hint else ""


def _unknown_rig_key(key: str, rig_file: str | Path,
                     experiment_keys: tuple[str, ...] = ()) -> RigFileError:
    """``experiment_keys``: the experiment's own keys of a section both have (``valve``)."""
    sections = _rig_keys(rig_file)
    section, _, name = key.partition(".")
    everything = [f"{s}.{k}" for s, keys in sections.items() for k in keys]
    if section in sections:
        near = _close(name, (*sections[section], *experiment_keys), 0.4)
        guess = f"did you mean '{section}.{near}'? " if near else _guess(key, everything)
        where = f"the keys of [{section}] are {', '.join(sections[section])}"
        if experiment_keys:
            where += (f"; an experiment's [{section}] has "
                      f"{', '.join(experiment_keys)}")
    else:
        guess = _guess(key, everything) or _guess(section, sections)
        where = f"its sections are {', '.join(sections)}"
    return RigFileError(f"no rig parameter {key!r} in this rig file; {guess}{where} (every rig "
                        "key with its unit and source is in the rig file; the schema is "
                        "hilqual.rig.RIG_SCHEMA)", file=str(rig_file), key=key)


def check_rig_keys(rig_overrides: Mapping[str, Any], rig_file: str | Path) -> None:
    """Every rig override names a parameter of the rig schema.

    Raises
    ------
    RigFileError
        Naming the rig file, the key, a close match and the valid keys of its section.
    """
    sections = _rig_keys(rig_file)
    for key in rig_overrides:
        section, _, name = key.partition(".")
        if name not in sections.get(section, ()):
            raise _unknown_rig_key(key, rig_file)


def _experiment_sections() -> dict[str, tuple[str, ...] | None]:
    """Top-level experiment keys -> their sub-keys (None: any, checked by the schema)."""
    from hilqual.catalogue import schema

    known: dict[str, tuple[str, ...] | None] = {name: None for name in
                                                 schema.Experiment.model_fields}
    known["setup"] = tuple(schema.Setup.model_fields)
    known["valve"] = tuple(schema.Valve.model_fields)
    return known


def check_experiment_keys(experiment_overrides: Mapping[str, Any], rig_file: str | Path,
                          experiment_file: str | Path) -> None:
    """Experiment overrides (``--set`` keys that are not rig parameters) name experiment keys.

    A key whose first part is a rig section but not an experiment key (``hose.length``), or
    ``valve.X`` that is neither the experiment's ``valve.command`` nor a rig valve key, is
    an unknown *rig* key.  Nested experiment keys are checked by the schema when the
    experiment loads with the override.

    Raises
    ------
    RigFileError, InputError
    """
    sections, known = _rig_keys(rig_file), _experiment_sections()
    for key in experiment_overrides:
        top, _, rest = key.partition(".")
        sub = rest.partition(".")[0]
        if top in sections and (top not in known or (known[top] is not None and rest
                                                     and sub not in known[top])):
            raise _unknown_rig_key(key, rig_file, known.get(top) or ())
        if top not in known:
            everything = [*known, *(f"{s}.{k}" for s, keys in sections.items() for k in keys)]
            raise InputError(f"{key!r} names neither an experiment value nor a rig parameter; "
                             f"{_guess(key, everything) or _guess(top, known)}experiment keys: "
                             f"{', '.join(known)} (experiments/README.md); rig keys: "
                             f"section.name as in {rig_file}", file=str(experiment_file), key=key)


def check_rigs(adapter, tasks) -> None:
    """Every rig the tasks run on loads with its overrides (an experiment's own rig file, a
    sweep point's ``rig.`` values; ``adapter`` is the run's rig as given, already loaded), and
    every experiment's environment is built on it: a negative mass, area or inertia is an
    input error now, not an error verdict of its task (once per experiment, overrides and
    rig: the seeds of a task share it).

    Raises
    ------
    RigFileError, InputError
    """
    from hilqual.adapters import make_adapter
    from hilqual.catalogue.loader import load_experiment
    from hilqual.catalogue.scenario import environment_on_rig
    from hilqual.suite.execute import rig_key

    given = (adapter.describe().get("file"), ())
    rigs, built = {}, set()
    for task in tasks:
        key = rig_key(task)
        if key not in rigs:
            rigs[key] = (adapter if key == given
                         else make_adapter(task.rig_path,
                                           overrides=task.rig_overrides or None)).parameters
        once = (key, task.source, repr(sorted(task.experiment_overrides.items())))
        if once not in built:
            built.add(once)
            environment_on_rig(load_experiment(task.source, overrides=task.experiment_overrides),
                               rigs[key])


def check_out_folder(run_dir: Path, key: str = "--out") -> None:
    """The run folder can be written, and holds no symbolic link where a run writes.

    Raises
    ------
    InputError
        ``--out`` exists and is not a folder, cannot be created, or a sub-folder of it
        (``traces/``) is a symbolic link or not a folder.
    """
    from hilqual.fileio import output_folder_problem

    problem = output_folder_problem(run_dir)
    if problem:
        raise InputError(f"the run folder {problem}", file=str(run_dir), key=key)
    for name in RUN_SUBFOLDERS:
        sub = Path(run_dir) / name
        if sub.is_symlink():
            raise InputError(f"{name}/ is a symbolic link (to {sub.readlink()}): a run writes "
                             "only into folders it creates; remove the link",
                             file=str(sub), key=key)
        if sub.exists() and not sub.is_dir():
            raise InputError(f"{name} exists and is not a folder", file=str(sub), key=key)


def check_history(path: Path, timeout_s: float) -> None:
    """The history can record the run at the end (read-only check; see the module doc)."""
    from hilqual import store

    store.database_problem(path, schema_version=store.SCHEMA_VERSION, timeout_s=timeout_s)


def read_baseline(path: str | Path):
    """(info, values) of a ``--baseline`` results.json.

    Raises
    ------
    InputError
        Missing, not a regular file, unreadable, not JSON, or not a results.json of schema 3 or 2.
    """
    from hilqual import store
    from hilqual.fileio import read_regular

    path = Path(path)
    try:
        read_regular(path)
    except FileNotFoundError:
        raise InputError("baseline results.json not found", file=str(path),
                         key="--baseline") from None
    except OSError as exc:
        raise InputError(f"cannot read the baseline: {exc.strerror or exc}", file=str(path),
                         key="--baseline") from None
    try:
        return store.baseline_from_results(path)
    except InputError as exc:
        at = f" (key '{exc.key}')" if exc.key else ""
        raise InputError(exc.problem + at, file=str(path), key="--baseline") from None
    except (OSError, ValueError, KeyError, TypeError, AttributeError, IndexError) as exc:
        raise InputError(f"not a results.json of schema 3 or 2: {type(exc).__name__}: {exc}",
                         file=str(path), key="--baseline") from None


def _seed_count(text: str) -> tuple[int, ...]:
    """``--seeds N``: seeds 0 … N-1."""
    count = int(text)
    if count == 0:
        raise InputError("--seeds 0 is a count of zero seeds; for seed 0 alone give --seed 0 "
                         "(or the list --seeds 0,)", key="--seeds")
    return tuple(range(check_count(count, "--seeds", high=MAX_SEEDS, what="seeds")))


def parse_seeds(text: str | None, seed: int | None = None) -> tuple[int, ...]:
    """``--seeds``: a count (``3`` → 0, 1, 2) or a list (``0,5,7``); ``--seed N`` → (N,).

    Seeds are non-negative integers without repeats (module doc: the bounds).
    """
    if seed is not None and text is not None:
        raise InputError("give --seed or --seeds, not both", key="--seeds")
    if seed is not None:
        values: tuple[int, ...] = (seed,)
    elif text is None:
        return DEFAULT_SEEDS
    else:
        parts = [p.strip() for p in str(text).split(",") if p.strip()]
        try:
            numbers = [int(p) for p in parts]
        except ValueError:
            raise InputError(f"--seeds takes a count or a comma list of integers, got {text!r}",
                             key="--seeds") from None
        if len(numbers) == 1 and "," not in str(text):
            return _seed_count(parts[0])
        values = tuple(numbers)
    if not values or any(v < 0 for v in values) or len(set(values)) != len(values):
        raise InputError(f"seeds must be distinct non-negative integers, got {list(values)}",
                         key="--seeds")
    check_count(len(values), "--seeds", high=MAX_SEEDS, what="seeds")
    for value in values:
        check_seed(value, "--seed" if seed is not None else "--seeds")
    return values
