"""A sweep's experiments: one file's experiment under many overrides, each built as
:func:`hilqual.catalogue.loader.experiment_from_data` builds it, and faster when the overrides
change only values inside a section (a sampled ``setup.oil_temperature``).
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Mapping

from pydantic import BaseModel

from hilqual.catalogue.consistency import consistency_problems
from hilqual.catalogue.experiment import Experiment
from hilqual.catalogue.loader import (_check_consistency, _check_sweep, _set_overrides,
                                      experiment_from_data)
from hilqual.qualify.figures import FigureTable, load_figures

__all__ = ["ExperimentVariants"]


def _plain_sections() -> dict[str, type]:
    """The top-level keys of an experiment validated alone: a plain model each, no constraint
    or validator of :class:`Experiment` on it (and none on the whole: then no key is)."""
    decorators = Experiment.__pydantic_decorators__
    if decorators.model_validators:
        return {}
    validated = {name for d in decorators.field_validators.values() for name in d.info.fields}
    return {name: field.annotation for name, field in Experiment.model_fields.items()
            if isinstance(field.annotation, type) and issubclass(field.annotation, BaseModel)
            and not field.metadata and name not in validated and "*" not in validated}


_SECTIONS = _plain_sections()


class _SealedRead(Exception):
    """A sealed value was read."""


def _refuse(value: "_Sealed", what: str, *_args) -> None:
    object.__getattribute__(value, "_reads").append(what)
    raise _SealedRead(what)


class _Sealed:
    """A probe's stand-in for an overridden value: reading it in any way -- an attribute
    (``__class__`` too, which ``isinstance`` asks of anything not an instance), a comparison,
    arithmetic, hashing, a conversion, formatting -- is noted in ``reads`` and raises.  Only
    its identity and ``type()`` are not seen, which no check of a validated value asks."""

    __slots__ = ("_reads",)

    def __init__(self, reads: list) -> None:
        object.__setattr__(self, "_reads", reads)

    def __getattribute__(self, name: str):
        _refuse(self, name)


for _name in ("eq ne lt le gt ge hash bool len iter next reversed contains getitem setitem "
              "delitem float int index complex round trunc floor ceil str repr format bytes "
              "neg pos abs invert add radd sub rsub mul rmul truediv rtruediv floordiv "
              "rfloordiv mod rmod divmod rdivmod pow rpow lshift rlshift rshift rrshift and "
              "rand or ror xor rxor matmul rmatmul call enter exit fspath setattr delattr "
              "reduce reduce_ex copy deepcopy length_hint").split():
    setattr(_Sealed, f"__{_name}__", lambda self, *args, _what=_name: _refuse(self, _what, *args))


class ExperimentVariants:
    """The experiments of one file's ``data`` under overrides (a sweep's samples):
    ``variants(overrides)`` equals ``experiment_from_data(data, path, figures=figures,
    rigs_dir=rigs_dir, overrides=overrides)``, and raises the same errors.

    When every override is a key inside sections validated alone (``setup.oil_temperature``:
    :func:`_plain_sections`), only those sections are copied and validated, into a copy of
    the nominal experiment (which shares its other values); its cross-key problems and the
    sweep's keys are checked again.  What else :func:`experiment_from_data` checks -- the
    figures, the criteria (:func:`~hilqual.catalogue.loader.resolve_criteria`), the rig
    file -- reads only the id, figures, criteria and rig, which no such override changes: the
    nominal passed them.  Any other override, and any failure of that path, goes the whole
    way (whose error is the one raised).  ``data`` is not modified.
    """

    def __init__(self, data: dict, path: str | Path, *, figures: FigureTable | None = None,
                 rigs_dir: str | Path | None = None):
        self._data, self._path, self._rigs_dir = data, Path(path), rigs_dir
        self._figures = load_figures() if figures is None else figures
        self.nominal = self._whole(None)
        self._probes: dict[frozenset, Experiment | None] = {}

    def _whole(self, overrides: Mapping[str, Any] | None) -> Experiment:
        return experiment_from_data(self._data, self._path, figures=self._figures,
                                    rigs_dir=self._rigs_dir, overrides=overrides)

    def __call__(self, overrides: Mapping[str, Any] | None) -> Experiment:
        """The experiment with ``overrides`` (the nominal one itself without any)."""
        if not overrides:
            return self.nominal
        paths = [key.split(".") for key in overrides]
        sections = {p[0] for p in paths if not (p[0] == "rig" and len(p) > 1)}
        if any(len(p) < 2 for p in paths) or not sections <= _SECTIONS.keys():
            return self._whole(overrides)
        data = dict(self._data)
        try:
            for name in sections & data.keys():
                data[name] = copy.deepcopy(data[name])
            _set_overrides(data, overrides)
            update = {name: _SECTIONS[name].model_validate(data[name]) for name in sections}
        except Exception:  # noqa: BLE001 - the whole way raises this input's own error
            return self._whole(overrides)
        experiment = self.nominal.model_copy(update=update)
        sealed = frozenset((p[0], p[1]) for p in paths if p[0] in sections)
        if not self._reads_none_of(sealed, update):
            _check_consistency(experiment, self._path)
        _check_sweep(data, self._path, experiment.id)
        return experiment

    def _reads_none_of(self, sealed: frozenset, update: Mapping[str, Any]) -> bool:
        """Whether the cross-key checks give the nominal's answer (no problem) on this
        variant: they read none of the ``sealed`` values (section, key) of a probe -- the
        nominal with those values :class:`_Sealed` -- and its other values are the variant's.

        The checks are a function of what they read, so on values equal to the probe's but
        at the sealed keys they answer as on the probe; a read of a sealed value (caught, or
        not) leaves the checks to run on each variant."""
        if sealed not in self._probes:
            self._probes[sealed] = self._probe(sealed)
        probe = self._probes[sealed]
        return probe is not None and all(
            model.model_fields_set == getattr(probe, section).model_fields_set
            and all(getattr(model, name) == getattr(probe, section).__dict__[name]
                    for name in type(model).model_fields if (section, name) not in sealed)
            for section, model in update.items())

    def _probe(self, sealed: frozenset) -> Experiment | None:
        """The nominal with the ``sealed`` values sealed, if the cross-key checks answer on
        it as on the nominal without reading one of them (else None)."""
        reads: list[str] = []
        update = {}
        for section in {section for section, _ in sealed}:
            model = getattr(self.nominal, section)
            names = {name for s, name in sealed if s == section}
            if not names <= type(model).model_fields.keys():
                return None
            update[section] = model.model_copy(update={name: _Sealed(reads) for name in names})
        probe = self.nominal.model_copy(update=update)
        try:
            same = list(consistency_problems(probe)) == list(consistency_problems(self.nominal))
        except Exception:  # noqa: BLE001 - a sealed value read: the checks run on each variant
            return None
        return probe if same and not reads else None
