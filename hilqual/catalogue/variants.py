"""A sweep's experiments: one file's experiment under many overrides, each built as
:func:`hilqual.catalogue.loader.experiment_from_data` builds it, and faster when the overrides
change only values inside a section (a sampled ``setup.oil_temperature``).
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Mapping

from pydantic import BaseModel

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


class ExperimentVariants:
    """The experiments of one file's ``data`` under overrides (a sweep's samples):
    ``variants(overrides)`` equals ``experiment_from_data(data, path, figures=figures,
    rigs_dir=rigs_dir, overrides=overrides)``, and raises the same errors.

    When every override is a key inside sections validated alone (``setup.oil_temperature``:
    :func:`_plain_sections`), only those sections are copied and validated, into a copy of
    the nominal experiment (which shares its other values); its cross-key problems
    (:func:`~hilqual.catalogue.consistency.consistency_problems`) and the sweep's keys are
    checked again.  What else :func:`experiment_from_data` checks -- the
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
        _check_consistency(experiment, self._path)
        _check_sweep(data, self._path, experiment.id)
        return experiment
